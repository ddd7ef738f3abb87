#pragma once
// What the training stages share (`effort train`'s VAE and denoiser, `effort distill`): a run's
// datasets and effort files, a global batch's shard for this rank, and the checks that every rank
// trains on the same data in the same folder.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <utility>

#include "framework/core/config.h"
#include "framework/data/content_speed.h"
#include "framework/data/dataset.h"
#include "framework/model/conditions.h"
#include "framework/motion/effort_metrics.h"
#include "framework/train/motion_batcher.h"
#include "framework/train/train_sync.h"
#include "framework/train/trainer.h"

namespace effort {

/// Datasets and the effort normaliser of a run.
struct RunData {
  std::unique_ptr<Dataset> train, val;
  EffortNormaliser norm;
  ContentSpeed speed;  // what the adverb baseline's captions are relative to
};

/// The experiment's training and validation splits, and the run's effort files (normalisation,
/// range, content speed), measured by rank 0 where the run folder lacks them and read otherwise.
RunData load_data(const Config& cfg, const std::string& run_dir, TrainSync& sync);

/// A global batch's plan and this rank's rows of it.
struct Shard {
  BatchPlan plan;
  size_t begin = 0, end = 0;
  Batch batch;
};
Shard shard_of(const MotionBatcher& batcher, BatchPlan plan, const TrainSync& sync);
/// The whole batch a shard's loss is a share of.
BatchTotals totals_of(const Batch& b);

/// A batch size that every rank can take a share of; an Error naming `section` otherwise.
void check_batch(const TrainSettings& s, const TrainSync& sync, const std::string& section);
/// The longest training window: data.max_frames, cut to train.crop_frames.
int max_frames(const Config& cfg);

/// A stage's batchers over the training and validation data (seeded `seed` and `seed + 1`), its
/// trainer settings (train.SECTION, seeded `seed`, the batch checked against the ranks) and its
/// fixed validation shard (up to 64 motions, planned with `plan_seed`).
struct StageBatches {
  StageBatches(const Config& cfg, const RunData& d, int downsample, const std::string& section, uint64_t seed,
               uint64_t plan_seed, const TrainSync& sync);
  MotionBatcher train, val;
  TrainSettings settings;
  Shard val_shard;
};

/// Every motion's id and length, in order: equal on two ranks only if they read the same data.
std::string dataset_fingerprint(const Dataset& data);
/// Rank 0 prepares the run folder and the others read it, so they must see the same folder.
void check_shared_run_folder(const std::string& run_dir, TrainSync& sync);

}  // namespace effort
