#pragma once
// Random training batches from a Dataset: a random window of each motion (length a multiple of
// the VAE's downsampling), normalised features, padding masks, one caption per motion and the
// window's effort metrics relative to the baseline.
#include <torch/torch.h>

#include <random>
#include <string>
#include <vector>

#include "framework/data/dataset.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_normaliser.h"

namespace effort {

/// Which windows and captions make up one batch, drawn before any tensor is made, so that each
/// rank can build just its rows of the same global batch.
struct BatchPlan {
  std::vector<size_t> items;
  std::vector<std::pair<int, int>> windows;  // (start, length) in feature frames
  std::vector<size_t> captions;              // index into the motion's captions
  int longest = 0;
  size_t size() const { return items.size(); }
  /// Rows [first, second) of rank `rank` of `world`: contiguous, sizes differing by at most one.
  std::pair<size_t, size_t> shard(int rank, int world) const;
  int64_t valid_frames() const;
};

struct Batch {
  torch::Tensor features;  // [B, T, 263] normalised
  torch::Tensor mask;      // [B, T] bool, true = valid frame
  torch::Tensor effort;    // [B, G, 2] relative
  std::vector<std::string> captions;
  std::vector<std::string> ids;  // the dataset's motion ids
  std::vector<int> lengths;
  // The whole batch these rows belong to (all ranks' rows): losses divide by its totals.
  int64_t total_rows = 0, total_frames = 0;
};

/// Batches of one dataset; with a grouping of no groups, batches carry no effort ([B, 0, 2]).
class MotionBatcher {
 public:
  MotionBatcher(const Dataset& data, const Grouping& grouping, const EffortNormaliser& norm, int multiple,
                int max_frames, uint64_t seed);
  /// The random batch of training step `step`: a function of the seed and the step alone.
  BatchPlan plan(int batch_size, long step) const;
  /// A fixed batch (motions spread evenly over the dataset) for validation.
  BatchPlan fixed_plan(int batch_size, uint64_t seed) const;
  /// Rows [begin, end) of a plan, padded to the plan's longest window.
  Batch make(const BatchPlan& plan, size_t begin, size_t end) const;
  Batch next(int batch_size, long step) const { return whole(plan(batch_size, step)); }
  Batch fixed(int batch_size, uint64_t seed) const { return whole(fixed_plan(batch_size, seed)); }

 private:
  Batch whole(const BatchPlan& p) const { return make(p, 0, p.size()); }
  BatchPlan draw(std::vector<size_t> items, std::mt19937_64& rng) const;
  const Dataset& data_;
  const Grouping& grouping_;
  const EffortNormaliser& norm_;
  int multiple_, max_frames_;
  uint64_t seed_;
};

}  // namespace effort
