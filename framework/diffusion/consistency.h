#pragma once
// Latent consistency models (Luo et al. 2023; MotionLCM, Dai et al. 2024) on the paper's
// v-prediction schedule: a student f(z_t, t, w) that maps any point of the teacher's guided
// probability-flow ODE to its clean end in one pass, f = c_skip(t) z_t + c_out(t) x0(z_t, v),
// with f(z, 0) = z. It is trained on a grid of every `skip`-th timestep (the skipping-step solver)
// and samples at a few of the grid's points, noising each clean estimate afresh to the next.
#include <torch/torch.h>

#include <vector>

#include "framework/diffusion/noise_schedule.h"

namespace effort {

/// LCM's boundary scalings at timestep t (sigma_data 0.5, the timestep scaled by 10): at t = 0
/// (1, 0); at any grid point above it, nearly (0, 1).
struct ConsistencyScalings {
  double skip = 1, out = 0;
};
ConsistencyScalings consistency_scalings(int t);

/// The student's clean estimate f from its v prediction at z_t, one timestep per row (t: int64 [B]).
torch::Tensor consistency_output(const NoiseSchedule& schedule, const torch::Tensor& z_t, const torch::Tensor& v,
                                 const torch::Tensor& t);

/// The solver's grid: skip - 1, 2 skip - 1, ... up to train_steps - 1 (train_steps / skip points).
std::vector<int> consistency_grid(int train_steps, int skip);

/// The timesteps a consistency model samples at, noisiest first: `steps` of the grid evenly
/// spaced from its top (LCM's: 4 of a 50-point grid of 1000 are 999, 759, 519, 279). An Error
/// unless 1 <= steps <= the grid's size.
std::vector<int> consistency_timesteps(int train_steps, int skip, int steps);

}  // namespace effort
