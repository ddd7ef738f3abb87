#include "framework/train/experiment_runner.h"
#include "framework/core/json.h"
#include "framework/diffusion/diffusion_settings.h"
#include "framework/run/checkpoint_store.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>
#include <sstream>
#include <tuple>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/registry.h"
#include "framework/core/resources.h"
#include "framework/core/seeding.h"
#include "framework/core/strings.h"
#include "framework/data/content_speed.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/diffusion/noise_schedule.h"
#include "framework/model/effort_model.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"
#include "framework/run/run_files.h"
#include "framework/train/caption_dropout.h"
#include "framework/train/motion_batcher.h"
#include "framework/train/trainer.h"

namespace fs = std::filesystem;

namespace effort {

namespace {

/// Datasets and the effort normaliser of a run.
struct RunData {
  std::unique_ptr<Dataset> train, val;
  EffortNormaliser norm;
  ContentSpeed speed;  // what the adverb baseline's captions are relative to
};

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

/// A global batch's plan and this rank's rows of it.
struct Shard {
  BatchPlan plan;
  size_t begin = 0, end = 0;
  Batch batch;
};

Shard shard_of(const MotionBatcher& batcher, BatchPlan plan, const TrainSync& sync) {
  Shard s;
  s.plan = std::move(plan);
  std::tie(s.begin, s.end) = s.plan.shard(sync.rank(), sync.world());
  s.batch = batcher.make(s.plan, s.begin, s.end);
  return s;
}

BatchTotals totals_of(const Batch& b) { return {b.total_rows, b.total_frames}; }

/// A batch size that every rank can take a share of.
void check_batch(const TrainSettings& s, const TrainSync& sync, const std::string& section) {
  if (s.batch_size < sync.world())
    throw Error(ErrorCode::kConfig, section + ".batch_size",
                std::to_string(s.batch_size) + " is the global batch and must be at least the number of ranks (" +
                    std::to_string(sync.world()) + ")");
}

int max_frames(const Config& cfg) {
  return static_cast<int>(std::min(cfg.at("data.max_frames").as<long>(), cfg.at("train.crop_frames").as<long>()));
}

void train_vae(Config& cfg, const std::string& run_dir, RunData& d, bool resume, TrainSync& sync) {
  auto vae = build_vae(cfg);
  const Grouping& g = SkeletonDef::builtin().effort_regions();
  uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  MotionBatcher batcher(*d.train, g, d.norm, static_cast<int>(vae->downsample()), max_frames(cfg), seed);
  MotionBatcher val_batcher(*d.val, g, d.norm, static_cast<int>(vae->downsample()), max_frames(cfg), seed + 1);
  TrainSettings s = TrainSettings::from(ConfigNode(cfg, "train.vae"));
  s.seed = seed;
  check_batch(s, sync, "train.vae");
  Shard val =
      shard_of(val_batcher, val_batcher.fixed_plan(std::min<int>(64, static_cast<int>(d.val->size())), seed), sync);
  Trainer trainer(run_dir + "/vae", "vae", s, *vae, sync);
  trainer.run(
      [&](long step, std::map<std::string, double>& parts) {
        Batch b = shard_of(batcher, batcher.plan(s.batch_size, step), sync).batch;
        return vae->loss(b.features, b.mask, &parts, totals_of(b));
      },
      [&] {
        // A small validation set can leave a rank without rows: its share is then zero.
        if (val.end == val.begin) return 0.0;
        return vae->loss(val.batch.features, val.batch.mask, nullptr, totals_of(val.batch)).item<double>();
      },
      resume);
}

/// Returns the denoiser trainer, finished.
std::pair<long, double> train_denoiser(Config& cfg, const std::string& run_dir, RunData& d, bool resume,
                                       TrainSync& sync) {
  auto vae = build_vae(cfg);
  CheckpointStore::load_weights(run_dir + "/vae", *vae);
  vae->eval();
  for (auto& p : vae->parameters()) p.set_requires_grad(false);
  EffortModel model(cfg, *vae);
  if (!sync.writer()) sync.barrier();  // rank 0 fits and saves the vocabulary and the latent scale
  if (fs::exists(run_dir + "/vocab.txt") || !sync.writer()) {
    model->text().load_extra(run_dir);
  } else {
    std::vector<std::string> captions;
    for (size_t i = 0; i < d.train->size(); ++i)
      for (const auto& c : d.train->item(i).captions) captions.push_back(model->conditioning().caption(c.text, 1.0));
    // Whatever words the conditioning adds at other speeds (the adverb baseline's) must be known too.
    for (double speed : {0.7, 0.8, 0.9, 1.1, 1.2, 1.3}) captions.push_back(model->conditioning().caption("", speed));
    model->text().fit(captions);
    model->text().save_extra(run_dir);
  }
  const Grouping& g = SkeletonDef::builtin().effort_regions();
  uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  const int ds = static_cast<int>(vae->downsample());
  MotionBatcher batcher(*d.train, g, d.norm, ds, max_frames(cfg), seed + 7);
  MotionBatcher val_batcher(*d.val, g, d.norm, ds, max_frames(cfg), seed + 8);
  TrainSettings s = TrainSettings::from(ConfigNode(cfg, "train.denoiser"));
  s.seed = seed + 7;
  check_batch(s, sync, "train.denoiser");
  Shard val =
      shard_of(val_batcher, val_batcher.fixed_plan(std::min<int>(64, static_cast<int>(d.val->size())), seed), sync);

  // Latents are scaled to unit variance, measured once on training batches.
  double scale = 0;
  std::string lp = run_dir + "/latent.yaml";
  if (fs::exists(lp) || !sync.writer()) {
    scale = YAML::Load(read_file(lp))["scale"].as<double>();
  } else {
    torch::NoGradGuard ng;
    MotionBatcher probe(*d.train, g, d.norm, ds, max_frames(cfg), seed + 9);
    std::vector<torch::Tensor> zs;
    for (int i = 0; i < 8; ++i) {
      Batch b = probe.next(32, i);
      auto z = vae->encode(b.features).mean;
      auto m = b.mask.index({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, ds)});
      zs.push_back(z.index({m}));
    }
    scale = 1.0 / torch::cat(zs).std().item<double>();
    char text[96];
    std::snprintf(text, sizeof text, "# Latents are multiplied by this before diffusion.\nscale: %.17g\n", scale);
    write_file_atomic(lp, text);
  }
  if (sync.writer()) sync.barrier();
  const NoiseSchedule sched = DiffusionSettings::read(cfg).noise_schedule();
  const double drop = cfg.at("train.caption_dropout").as<double>();
  const int64_t groups = vae->latent_groups(), channels = vae->latent_channels();

  // This rank's share of the loss over the whole batch: summed over ranks, the whole batch's loss.
  auto loss_of = [&](const Batch& b, const torch::Tensor& t, const torch::Tensor& eps,
                     const std::vector<bool>& dropped) {
    torch::Tensor z0;
    {
      torch::NoGradGuard ng;
      z0 = vae->encode(b.features).mean * scale;
    }
    auto lmask = b.mask.index({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, ds)});
    auto zt = sched.add_noise(z0, eps, t);
    auto target = sched.v_target(z0, eps, t);
    std::vector<std::string> caps;
    auto speeds = b.effort.select(2, 0).mean(1);
    auto speed = speeds.accessor<float, 1>();
    for (size_t i = 0; i < b.captions.size(); ++i)
      caps.push_back(dropped[i] ? std::string()
                                : model->conditioning().caption(
                                      b.captions[i], d.speed.speed(b.ids[i], speed[static_cast<int64_t>(i)])));
    auto v = model(zt, t, caps, b.effort, lmask.logical_not());
    auto m = lmask.unsqueeze(-1).unsqueeze(-1).to(v.dtype());
    const double latent_frames = static_cast<double>(b.total_frames / ds);
    return ((v - target).pow(2) * m).sum() / std::max(1.0, latent_frames * static_cast<double>(groups * channels));
  };
  // Timesteps, noise and dropped captions are drawn for the whole batch, then sliced to the rows.
  auto draws = [&](const Shard& sh, at::Generator gen, double drop_p, uint64_t drop_seed) {
    const int64_t n = static_cast<int64_t>(sh.plan.size()), b0 = static_cast<int64_t>(sh.begin),
                  b1 = static_cast<int64_t>(sh.end);
    auto t = torch::randint(0, sched.steps(), {n}, gen, torch::kLong).slice(0, b0, b1);
    auto eps = torch::randn({n, sh.plan.longest / ds, groups, channels}, gen, torch::kFloat32).slice(0, b0, b1);
    std::vector<bool> all = caption_drops(n, drop_p, drop_seed);
    std::vector<bool> dropped(all.begin() + b0, all.begin() + b1);
    return std::make_tuple(t, eps, dropped);
  };

  torch::Tensor val_t, val_eps;
  std::vector<bool> val_kept;
  std::tie(val_t, val_eps, val_kept) = draws(val, at::detail::createCPUGenerator(seed + 12), 0.0, 0);
  Trainer trainer(run_dir + "/denoiser", "denoiser", s, *model, sync);
  trainer.run(
      [&](long step, std::map<std::string, double>& parts) {
        Shard sh = shard_of(batcher, batcher.plan(s.batch_size, step), sync);
        auto [t, eps, dropped] =
            draws(sh, at::detail::createCPUGenerator(mix_seed(seed + 12, static_cast<uint64_t>(step))), drop,
                  mix_seed(seed + 11, static_cast<uint64_t>(step)));
        // This rank's share of the batch's dropped fraction: summed over ranks, the whole batch's.
        parts["captions_dropped"] =
            static_cast<double>(std::count(dropped.begin(), dropped.end(), true)) / static_cast<double>(sh.plan.size());
        return loss_of(sh.batch, t, eps, dropped);
      },
      [&] { return val.end == val.begin ? 0.0 : loss_of(val.batch, val_t, val_eps, val_kept).item<double>(); }, resume);
  return {trainer.step(), trainer.best_val()};
}

/// Every motion's id and length, in order: equal on two ranks only if they read the same data.
std::string dataset_fingerprint(const Dataset& data) {
  std::string f;
  for (size_t i = 0; i < data.size(); ++i) f += data.item(i).id + ":" + std::to_string(data.item(i).frames()) + "\n";
  return f;
}

/// Rank 0 prepares the run folder and the others read it, so they must see the same folder.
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

}  // namespace

void train_experiment(Config cfg, const std::string& run_dir, const std::string& stage, bool resume, TrainSync& sync) {
  if (stage != "all" && stage != "vae" && stage != "denoiser")
    throw Error(ErrorCode::kInvalidArgument, "train", "--stage must be all, vae or denoiser, got '" + stage + "'");
  std::error_code ec;
  if (sync.writer()) fs::create_directories(run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, run_dir, "cannot create run folder: " + ec.message());
  {
    // What may differ between ranks (threads, rendezvous) is left out of the comparison.
    Config same = cfg;
    same.erase("distributed");
    same.erase("train.threads");
    sync.check_same("the resolved experiment config (with --stage and --resume)",
                    same.dump(false) + "\nstage: " + stage + "\nresume: " + (resume ? "auto" : "no"));
  }
  check_shared_run_folder(run_dir, sync);
  // Built once up front, so that a text encoder that cannot load (CLIP without its weights) fails
  // before the VAE trains, not after.
  if (stage != "vae") Registry<TextEncoder>::instance().create(ConfigNode(cfg, "text"));
  // Seeded after that check, whose random initialisation would otherwise make `--stage vae`
  // train a different VAE than `--stage all` (and break resuming across the two).
  torch::manual_seed(static_cast<uint64_t>(cfg.at("seed").as<long>()));
  RunData d = load_data(cfg, run_dir, sync);
  sync.check_same("the training data (ids and lengths)", dataset_fingerprint(*d.train) + dataset_fingerprint(*d.val));
  if (sync.writer()) write_run_files(cfg, run_dir, *d.train);
  if (stage == "all" || stage == "vae") train_vae(cfg, run_dir, d, resume, sync);
  std::pair<long, double> denoiser{-1, 0};
  if (stage == "all" || stage == "denoiser") denoiser = train_denoiser(cfg, run_dir, d, resume, sync);
  // The resolved config, now with the sizes derived from the VAE and text encoder.
  if (sync.writer()) {
    write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));
    // Written last: a sweep takes a run with this file as finished and does not train it again.
    if (denoiser.first >= 0)
      write_json_file(run_dir + "/finished.json",
                      {{"denoiser_steps", denoiser.first}, {"best_val", json_number(denoiser.second)}});
    log::info("run written to ", run_dir);
  }
}

}  // namespace effort
