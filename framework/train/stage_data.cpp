#include "framework/train/stage_data.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <tuple>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/registry.h"
#include "framework/data/prepare.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

/// The original (not augmented) motions of a dataset, or all of them if it has no originals.
struct Originals : Dataset {
  const Dataset& base;
  std::vector<size_t> idx;
  explicit Originals(const Dataset& b) : base(b) {
    for (size_t i = 0; i < b.size(); ++i)
      if (!is_augmented_copy_id(b.item(i).id)) idx.push_back(i);
    if (idx.empty())
      for (size_t i = 0; i < b.size(); ++i) idx.push_back(i);
  }
  size_t size() const override { return idx.size(); }
  const MotionItem& item(size_t i) const override { return base.item(idx[i]); }
  const NdArray& mean() const override { return base.mean(); }
  const NdArray& std() const override { return base.std(); }
  NdArray joints(size_t i) const override { return base.joints(idx[i]); }
  std::string describe() const override { return base.describe(); }
};

}  // namespace

RunData load_data(const Config& cfg, const std::string& run_dir, TrainSync& sync) {
  RunData d;
  d.train = Registry<Dataset>::instance().create(ConfigNode(cfg, "data"));
  if (sync.writer()) log::info("train data: ", d.train->describe());
  Config vc = cfg;
  vc.set("data.split", YAML::Node("val"), Source{"validation"});
  vc.set("data.augmented", YAML::Node(false), Source{"validation"});
  try {
    d.val = Registry<Dataset>::instance().create(ConfigNode(vc, "data"));
  } catch (const Error& e) {
    log::warn("no validation split (", e.what(), "); validating on the training data");
    d.val = Registry<Dataset>::instance().create(ConfigNode(cfg, "data"));
  }
  const Grouping& g = SkeletonDef::builtin().effort_regions();
  std::string np = run_dir + "/effort_normalisation.yaml", sp = run_dir + "/content_speed.yaml";
  if (!sync.writer()) {
    sync.barrier();  // rank 0 writes both files
    d.norm = EffortNormaliser::from_yaml(read_file(np), np);
    d.speed = ContentSpeed::from_yaml(read_file(sp), sp);
    return d;
  }
  Originals originals(*d.train);
  // Both run files are measured on the originals' full-length effort: one pass for the two.
  std::vector<EffortTable> tables;
  auto effort_tables = [&]() -> const std::vector<EffortTable>& {
    if (tables.empty())
      for (size_t i = 0; i < originals.size(); ++i)
        tables.push_back(compute_effort(hml::recover_from_ric(originals.item(i).features), g));
    return tables;
  };
  if (fs::exists(np)) {
    d.norm = EffortNormaliser::from_yaml(read_file(np), np);
  } else {
    // The run goes on with what the file says, as a resumed run will.
    write_file_atomic(np, EffortNormaliser::measure(effort_tables(), g).to_yaml());
    d.norm = EffortNormaliser::from_yaml(read_file(np), np);
  }
  // The range of effort the model is trained on (every training motion, copies included), which
  // requests are checked against (RequestLimits::max_effort).
  const std::string rp = run_dir + "/effort_range.yaml";
  if (!fs::exists(rp)) {
    std::vector<EffortTable> all;
    Progress progress("effort range", static_cast<long>(d.train->size()), "motions");
    for (size_t i = 0; i < d.train->size(); ++i, progress.advance())
      all.push_back(compute_effort(hml::recover_from_ric(d.train->item(i).features), g));
    progress.finish();
    write_file_atomic(rp, EffortNormaliser::measure_max(all, g).to_yaml(
                              "The largest effort of the training motions (copies included): requests past 1.5x it are "
                              "refused unless they allow extrapolation."));
  }
  if (fs::exists(sp)) {
    d.speed = ContentSpeed::from_yaml(read_file(sp), sp);
  } else {
    std::vector<std::pair<std::string, double>> rel;
    for (size_t i = 0; i < originals.size(); ++i)
      rel.push_back({originals.item(i).id, d.norm.mean_relative_peak(effort_tables()[i])});
    write_file_atomic(sp, ContentSpeed::measure(rel).to_yaml());
    d.speed = ContentSpeed::from_yaml(read_file(sp), sp);
  }
  sync.barrier();
  return d;
}

Shard shard_of(const MotionBatcher& batcher, BatchPlan plan, const TrainSync& sync) {
  Shard s;
  s.plan = std::move(plan);
  std::tie(s.begin, s.end) = s.plan.shard(sync.rank(), sync.world());
  s.batch = batcher.make(s.plan, s.begin, s.end);
  return s;
}

BatchTotals totals_of(const Batch& b) { return {b.total_rows, b.total_frames}; }

void check_batch(const TrainSettings& s, const TrainSync& sync, const std::string& section) {
  if (s.batch_size < sync.world())
    throw Error(ErrorCode::kConfig, section + ".batch_size",
                std::to_string(s.batch_size) + " is the global batch and must be at least the number of ranks (" +
                    std::to_string(sync.world()) + ")");
}

int max_frames(const Config& cfg) {
  return static_cast<int>(std::min(cfg.at("data.max_frames").as<long>(), cfg.at("train.crop_frames").as<long>()));
}

StageBatches::StageBatches(const Config& cfg, const RunData& d, int downsample, const std::string& section,
                           uint64_t seed, uint64_t plan_seed, const TrainSync& sync)
    : train(*d.train, SkeletonDef::builtin().effort_regions(), d.norm, downsample, max_frames(cfg), seed),
      val(*d.val, SkeletonDef::builtin().effort_regions(), d.norm, downsample, max_frames(cfg), seed + 1),
      settings(TrainSettings::from(ConfigNode(cfg, "train." + section))) {
  settings.seed = seed;
  check_batch(settings, sync, "train." + section);
  val_shard = shard_of(val, val.fixed_plan(std::min<int>(64, static_cast<int>(d.val->size())), plan_seed), sync);
}

std::string dataset_fingerprint(const Dataset& data) {
  std::string f;
  for (size_t i = 0; i < data.size(); ++i) f += data.item(i).id + ":" + std::to_string(data.item(i).frames()) + "\n";
  return f;
}

void check_shared_run_folder(const std::string& run_dir, TrainSync& sync) {
  if (sync.world() == 1) return;
  std::string token =
      sync.share(sync.writer() ? std::to_string(::getpid()) + "-" +
                                     std::to_string(std::chrono::steady_clock::now().time_since_epoch().count())
                               : "");
  std::string path = run_dir + "/.ranks-see-this-folder";
  if (sync.writer()) write_file_atomic(path, token);
  sync.barrier();
  std::error_code ec;
  bool same = fs::exists(path, ec) && read_file(path) == token;
  std::vector<double> missing{same ? 0.0 : 1.0};
  sync.sum(missing);
  sync.barrier();
  if (sync.writer()) fs::remove(path, ec);
  if (!same)
    throw Error(ErrorCode::kInvalidArgument, run_dir,
                "this rank does not see rank 0's run folder; with several machines the run folder must be on a shared "
                "filesystem at the same path");
  if (missing[0] > 0)
    throw Error(ErrorCode::kInvalidArgument, run_dir,
                std::to_string(static_cast<int>(missing[0])) +
                    " rank(s) do not see rank 0's run folder (it must be on a shared filesystem)");
}

}  // namespace effort
