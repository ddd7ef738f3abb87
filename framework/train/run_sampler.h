#pragma once
// Loads a trained run directory and generates motions with per-region effort control.
#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/model/effort_model.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_request.h"
#include "framework/motion/joints.h"
#include "framework/train/motion_batcher.h"

namespace effort {

struct SampleResult {
  NdArray features;  // (T, 263), unnormalised
  Joints joints;     // (T, 22, 3)
  EffortTable requested, measured;
};

class RunSampler {
 public:
  explicit RunSampler(const std::string& run_dir);
  /// `r` comes from resolve_request against limits(); `opt.on_step` may report progress or stop.
  SampleResult generate(const SampleRequest& r, const std::function<bool(int, int)>& on_step = {});
  /// What requests to this run are checked against (the run's sampling defaults included).
  RequestLimits limits() const;
  const EffortNormaliser& normaliser() const { return norm_; }
  const Config& config() const { return cfg_; }

 private:
  std::string dir_;
  Config cfg_;
  std::shared_ptr<MotionVae> vae_;
  EffortModel model_{nullptr};
  EffortNormaliser norm_;
  NdArray mean_, std_;
  double latent_scale_ = 1;
};

}  // namespace effort
