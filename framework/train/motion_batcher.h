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

namespace effort {

/// Typical effort used to normalise the model's effort input: peak per region and collective
/// per frame per region (so a window of any length can be compared with "typical").
struct EffortNormaliser {
  std::vector<std::string> regions;
  std::vector<double> peak, collective_per_frame;
  /// [G, 2] relative metrics of one motion: (peak / typical, collective / (typical per frame * steps)).
  std::vector<float> relative(const EffortTable& t) const;
  /// The absolute table a relative request means for a motion of `frames` frames.
  EffortTable absolute(const std::vector<float>& rel, int frames) const;
  std::string to_yaml() const;
  static EffortNormaliser from_yaml(const std::string& text, const std::string& source);
  /// Mean over regions of peak / typical peak: the one number the adverb baseline phrases.
  double mean_relative_peak(const EffortTable& t) const;
  /// Means over the effort tables of a dataset's motions (their full lengths).
  static EffortNormaliser measure(const std::vector<EffortTable>& tables, const Grouping& g);
};

struct Batch {
  torch::Tensor features;  // [B, T, 263] normalised
  torch::Tensor mask;      // [B, T] bool, true = valid frame
  torch::Tensor effort;    // [B, G, 2] relative
  std::vector<std::string> captions;
  std::vector<std::string> ids;  // the dataset's motion ids
  std::vector<int> lengths;
};

class MotionBatcher {
 public:
  MotionBatcher(const Dataset& data, const Grouping& grouping, const EffortNormaliser& norm, int multiple, int max_frames,
                uint64_t seed);
  Batch next(int batch_size);
  /// A fixed batch (same windows every call) for validation.
  Batch fixed(int batch_size, uint64_t seed) const;
  std::string rng_state() const;
  void set_rng_state(const std::string& s);

 private:
  Batch make(const std::vector<size_t>& items, std::mt19937_64& rng) const;
  const Dataset& data_;
  const Grouping& grouping_;
  const EffortNormaliser& norm_;
  int multiple_, max_frames_;
  std::mt19937_64 rng_;
};

}  // namespace effort
