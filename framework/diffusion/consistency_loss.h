#pragma once
// The loss of latent consistency distillation (LCM, Luo et al. 2023; MotionLCM, Dai et al.
// 2024), apart from the models that feed it: the teacher's guided DDIM step down the skipping
// grid, the target network's consistency output there, the student's at the start.
#include <torch/torch.h>

#include <functional>

#include "framework/diffusion/ddim_sampler.h"
#include "framework/diffusion/distill_settings.h"
#include "framework/diffusion/noise_schedule.h"

namespace effort {

/// The networks of one step. `teacher` is asked for its conditional rows, then its no-text rows
/// (guided_velocity); `target` and `student` are v-predictions at (z, t) under the batch's
/// guidance weights, which they are bound to.
struct ConsistencyNetworks {
  VelocityModel teacher;
  std::function<torch::Tensor(const torch::Tensor&z, const torch::Tensor&t)> target, student;
  /// The clean latents the teacher's step goes on with, from those it predicts at t (as
  /// DdimHooks::refine_x0: the effort term steers them; the noise estimate stays). Unset: as predicted.
  std::function<torch::Tensor(const torch::Tensor& x0, const torch::Tensor& t)> refine_x0;
  /// A loss on the student's consistency output at (z_t, t), added to the distance as it is (this
  /// rank's share of the batch's); unset: none.
  std::function<torch::Tensor(const torch::Tensor& online)> penalty;
};

/// One batch: clean latents z0 [B, T', G, C] and their noise, each row's grid point t [B] and
/// guidance weight w [B], the valid latent frames [B, T'] (bool), and what the summed distance is
/// divided by (the whole batch's valid latents, so that the ranks' shares sum to its loss).
struct ConsistencyBatch {
  torch::Tensor z0, eps, t, w, mask;
  double normaliser = 1;
};

/// z_t = add_noise(z0, eps, t); the teacher's DDIM step with v = v_u + w (v_c - v_u) (its clean
/// estimate through nets.refine_x0 where set) to t' = max(t - skip, 0); the distance (settings.loss) between the
/// student's consistency output at (z_t, t) and the target's at (z_t', t') (no gradient through the target or the
/// teacher), summed over valid latents and divided by the normaliser; plus nets.penalty of the student's output.
torch::Tensor consistency_loss(const NoiseSchedule& schedule, const DistillSettings& settings,
                               const ConsistencyNetworks& nets, const ConsistencyBatch& batch);

}  // namespace effort
