#pragma once
// DDIM sampling (Song et al. 2021) with eta = 0 over any number of steps, and classifier-free
// guidance where the unconditional branch drops the text but keeps the effort metrics (paper
// Eq. 12). Both branches go through the model in one batched forward pass.
#include <torch/torch.h>

#include <functional>
#include <vector>

#include "framework/diffusion/noise_schedule.h"

namespace effort {

/// The model as the sampler sees it: v = f(z_t [N, ...], t [N], drop_text [N] bool). The caller
/// binds the text and effort conditions (repeated twice for guidance) into the function.
using VelocityModel = std::function<torch::Tensor(const torch::Tensor& z, const torch::Tensor& t, const torch::Tensor& drop_text)>;

struct DdimOptions {
  int steps = 50;
  double guidance = 7.5;  // w; 1 disables the unconditional branch
  /// Called after every step with (step index, steps); return false to stop early (cancellation).
  std::function<bool(int, int)> on_step;
};

/// The timesteps DDIM visits, from noisiest to cleanest ("leading" spacing: 0, k, 2k, ... reversed).
std::vector<int> ddim_timesteps(int train_steps, int sample_steps);

/// v_u + w (v_c - v_u) from one forward pass over [z; z] with drop_text = [false...; true...].
torch::Tensor guided_velocity(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t, double w);

/// Runs DDIM from the noise `z_T`; returns the clean latents. Throws effort::Error if on_step
/// asks to stop.
torch::Tensor ddim_sample(const NoiseSchedule& schedule, const VelocityModel& model, torch::Tensor z_T, const DdimOptions& opt);

}  // namespace effort
