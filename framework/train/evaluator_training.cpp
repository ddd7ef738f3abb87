#include "framework/train/evaluator_training.h"

#include <filesystem>
#include <set>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/registry.h"
#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/model/text_motion_evaluator.h"
#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"
#include "framework/train/motion_batcher.h"
#include "framework/train/trainer.h"

namespace fs = std::filesystem;

namespace effort {

namespace {

std::unique_ptr<Dataset> split_of(const Config& cfg, const std::string& split) {
  return open_split(cfg, split, "train-evaluator");
}

/// Each motion's shared-caption group (shared_caption_groups).
std::vector<size_t> caption_groups(const Dataset& data) {
  std::vector<std::vector<std::string>> captions(data.size());
  for (size_t i = 0; i < data.size(); ++i)
    for (const auto& c : data.item(i).captions) captions[i].push_back(c.text);
  return shared_caption_groups(captions);
}

size_t distinct_groups(const BatchPlan& plan, const std::vector<size_t>& groups) {
  std::set<size_t> seen;
  for (size_t i : plan.items) seen.insert(groups[i]);
  return seen.size();
}

}  // namespace

EvaluatorTraining train_evaluator(Config& cfg, const std::string& run_dir, bool resume) {
  const uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  torch::manual_seed(seed);
  std::error_code ec;
  fs::create_directories(run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, run_dir, "cannot create run folder: " + ec.message());
  if (cfg.at("data.augmented").as<bool>())
    log::info("train-evaluator: real clips only (data.augmented is set to false)");
  cfg.set("data.augmented", YAML::Node(false), Source{"train-evaluator"});
  auto train = split_of(cfg, "train");
  log::info("evaluator train data: ", train->describe());
  std::unique_ptr<Dataset> val;
  try {
    val = split_of(cfg, "val");
  } catch (const Error& e) {
    log::warn("no validation split (", e.what(), "); validating on the training data");
    val = split_of(cfg, "train");
  }
  auto model = Registry<TextMotionEvaluator>::instance().create(ConfigNode(cfg, "evaluator"));
  if (fs::exists(run_dir + "/evaluator_vocab.txt")) {
    model->load_extra(run_dir);
  } else {
    std::vector<std::string> captions;
    for (size_t i = 0; i < train->size(); ++i)
      for (const auto& c : train->item(i).captions) captions.push_back(c.text);
    model->fit(captions);
    model->save_extra(run_dir);
  }
  write_npy(run_dir + "/Mean.npy", train->mean());
  write_npy(run_dir + "/Std.npy", train->std());
  write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));

  // No effort is needed: a batcher over no regions recovers no joints.
  static const Grouping no_regions;
  static const EffortNormaliser no_norm;
  const int max_frames = static_cast<int>(cfg.at("data.max_frames").as<long>());
  MotionBatcher batcher(*train, no_regions, no_norm, model->frame_multiple(), max_frames, seed + 21);
  auto val_batcher =
      std::make_unique<MotionBatcher>(*val, no_regions, no_norm, model->frame_multiple(), max_frames, seed + 22);
  TrainSettings s = TrainSettings::from(ConfigNode(cfg, "train.evaluator"));
  s.seed = seed + 21;
  if (s.batch_size < 2)
    throw Error(ErrorCode::kConfig, "train.evaluator.batch_size", "a contrastive batch needs at least 2 motions");
  const std::vector<size_t> train_groups = caption_groups(*train);
  std::vector<size_t> val_groups = caption_groups(*val);
  BatchPlan val_plan = val_batcher->fixed_plan(std::min<int>(64, static_cast<int>(val->size())), seed);
  // A validation batch whose motions all share one caption scores 0 whatever the weights, and the
  // best checkpoint would be the first.
  if (distinct_groups(val_plan, val_groups) < 2) {
    log::warn(
        "the validation split has fewer than 2 distinct captions; validating on a fixed batch of the training data");
    val = split_of(cfg, "train");
    val_groups = caption_groups(*val);
    val_batcher =
        std::make_unique<MotionBatcher>(*val, no_regions, no_norm, model->frame_multiple(), max_frames, seed + 22);
    val_plan = val_batcher->fixed_plan(std::min<int>(64, static_cast<int>(val->size())), seed);
  }
  const Batch val_batch = val_batcher->make(val_plan, 0, val_plan.size());
  // Rows whose motions share a caption are neither positives nor negatives of each other.
  auto loss_of = [&](const std::vector<size_t>& groups, const BatchPlan& plan, const Batch& b) {
    const int64_t n = static_cast<int64_t>(plan.size());
    auto same = torch::zeros({n, n}, torch::kBool);
    auto sa = same.accessor<bool, 2>();
    for (int64_t i = 0; i < n; ++i)
      for (int64_t j = 0; j < n; ++j)
        sa[i][j] = groups[plan.items[static_cast<size_t>(i)]] == groups[plan.items[static_cast<size_t>(j)]];
    return model->loss(model->embed_motion(b.features, b.lengths), model->embed_text(b.captions), same);
  };
  Trainer trainer(run_dir + "/evaluator", "evaluator", s, *model);
  trainer.run(
      [&](long step, std::map<std::string, double>&) {
        BatchPlan plan = batcher.plan(s.batch_size, step);
        return loss_of(train_groups, plan, batcher.make(plan, 0, plan.size()));
      },
      [&] { return loss_of(val_groups, val_plan, val_batch).item<double>(); }, resume);

  return {trainer.step(), trainer.best_val()};
}

}  // namespace effort
