#pragma once
// The effort metrics (paper Eq. 1-4) as differentiable tensor functions of HumanML3D features,
// so that sampling can steer a predicted motion toward requested per-region efforts (the effort
// term of framework/sampling/effort_term.h). The double-precision reference implementations are
// hml::recover_from_ric and compute_effort; these agree with them to float precision.
#include <torch/torch.h>

#include <vector>

#include "framework/motion/skeleton.h"

namespace effort {

/// Joint positions [T, J, 3] from unnormalised features [T, 263] (HumanML3D's recover_from_ric);
/// [B, T, 263] gives [B, T, J, 3], each row on its own.
torch::Tensor joints_from_features(const torch::Tensor& features, int joints = 22);

/// Per-region peak and collective [G] of joints [T, J, 3] sampled at 20 fps ([B, G] of [B, T, J, 3]).
struct RegionEffortTensors {
  torch::Tensor peak, collective;
};
/// With `peak_softness` > 0 the peak's value is still the largest frame's, but its gradient is a
/// log-sum-exp's at temperature softness x peak: spread over the frames near the peak, so that a
/// step lowering it lowers them all rather than the one frame that happens to be largest.
RegionEffortTensors region_effort(const torch::Tensor& joints, const Grouping& grouping, double peak_softness = 0);

/// plausibility's foot_skate (framework/motion/plausibility.h) of joints [B, T >= 2, J, 3]: [B],
/// each row's contact-weighted horizontal speed of the `feet` joints. The contact weights and the
/// floor are taken as constants: the gradient slows a planted foot, it never lifts one.
torch::Tensor foot_skate(const torch::Tensor& joints, const std::vector<int>& feet);

}  // namespace effort
