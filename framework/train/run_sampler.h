#pragma once
// Loads a trained run directory and generates motions with per-region effort control.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/model/effort_model.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/joints.h"
#include "framework/train/motion_batcher.h"

namespace effort {

/// One generation request.
struct SampleRequest {
  std::string prompt;
  int frames = 120;  // rounded up to a multiple of the VAE's downsampling
  uint64_t seed = 0;
  std::vector<float> effort;  // [G * 2] relative to typical (1 = typical), (peak, collective) per region
  int steps = 50;
  double guidance = 7.5;
  double effort_guidance = 0;  // w_e of guided_velocity (framework/diffusion/ddim_sampler.h)
};

struct SampleResult {
  NdArray features;  // (T, 263), unnormalised
  Joints joints;     // (T, 22, 3)
  EffortTable requested, measured;
};

class RunSampler {
 public:
  explicit RunSampler(const std::string& run_dir);
  SampleResult generate(const SampleRequest& r);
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
