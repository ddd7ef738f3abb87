#pragma once
// DDIM sampling (Song et al. 2021) with eta = 0 over any number of steps, and classifier-free
// guidance where the unconditional branch drops the text but keeps the effort metrics (paper
// Eq. 12). Optional effort guidance (ours, off by default) adds a third branch with the
// reference (typical) effort. All branches go through the model in one batched forward pass.
// The same loop samples a distilled consistency model (framework/diffusion/consistency.h): one
// pass per step, the guidance weight an input of the model, each clean estimate noised afresh.
#include <torch/torch.h>

#include <functional>
#include <vector>

#include "framework/diffusion/noise_schedule.h"

namespace effort {

/// The conditions one row of a batched forward pass gets.
enum class Branch {
  kConditional,      // the caption and the requested effort
  kNoText,           // no caption, the requested effort (the paper's unconditional branch)
  kReferenceEffort,  // the caption and the typical effort (all 1): the effort guidance's reference
};

/// The model as the sampler sees it: v = f(z_t [N, ...], t [N], branch of each row). The caller
/// binds the text and effort conditions of each branch into the function.
using VelocityModel =
    std::function<torch::Tensor(const torch::Tensor& z, const torch::Tensor& t, const std::vector<Branch>& rows)>;

struct DdimOptions {
  int steps = 50;
  double guidance = 7.5;         // w; 1 disables the unconditional branch
  double effort_guidance = 0.0;  // w_e; 0 (the paper) disables the reference-effort branch
  /// The noisiest steps not run: z_T is then the latent at the timestep after them (an edit
  /// starts from a given motion noised to that level). Step indices passed to the hooks count
  /// the steps run, of `steps - skip_steps`.
  int skip_steps = 0;
  /// A consistency model's multistep sampling at `steps` points of the grid of every
  /// `consistency_skip`-th timestep: the model's clean estimate at each step, noised to the next
  /// step's level with DdimHooks::fresh_noise; guidance is then the model's business.
  bool consistency = false;
  int consistency_skip = 20;
  /// The share gamma of fresh noise in a consistency step's noise: gamma * fresh + sqrt(1 -
  /// gamma^2) * the noise the step's own clean estimate implies. 1: LCM's multistep sampling;
  /// 0: deterministic, each step on the DDIM path through the student's clean estimate (fresh
  /// noise at every step adds motion detail the estimate did not have).
  double consistency_noise = 1.0;
};

/// What a sampler adds to DDIM's steps: the one seam between the diffusion loop and sampling's
/// features (the effort term, an edit's held groups, progress and cancellation). Each default
/// changes nothing.
class DdimHooks {
 public:
  virtual ~DdimHooks() = default;
  /// The clean latents DDIM goes on with, from the ones predicted at `step` of `steps` (the rows
  /// still sampled): the differentiable effort term steers them. The noise estimate stays.
  virtual torch::Tensor refine_x0(const torch::Tensor& x0, int step, int steps) { return x0; }
  /// The latents DDIM goes on with after a step, at timestep `t` (-1: clean, after the last): an
  /// edit holds the latent groups it keeps.
  virtual torch::Tensor constrain(const torch::Tensor& z, int t) { return z; }
  /// After every step, the last one included: which of the `rows` still sampled go on (a batch
  /// of requests drops the cancelled ones); the model then gets only those, and the result holds
  /// only the rows kept after the last step.
  virtual std::vector<bool> keep(int step, int steps, int64_t rows) { return std::vector<bool>(rows, true); }
  /// The fresh noise a consistency sampler adds to the clean estimate after `step` (of the rows
  /// still sampled, `like`'s shape): a sampler seeds each request's own.
  virtual torch::Tensor fresh_noise(int step, const torch::Tensor& like) { return torch::randn_like(like); }
};

/// The timesteps DDIM visits, from noisiest to cleanest ("leading" spacing: 0, k, 2k, ... reversed).
std::vector<int> ddim_timesteps(int train_steps, int sample_steps);
/// The timesteps `opt` visits: DDIM's, or a consistency model's (consistency_timesteps).
std::vector<int> sampler_timesteps(int train_steps, const DdimOptions& opt);

/// v_u + w (v_c - v_u) + w_e (v_c - v_r) from one forward pass over [z; z; z], the rows of
/// each branch together (conditional, no text, reference effort), a branch left out when its
/// weight makes it vanish (w = 1, w_e = 0). The effort term pushes the motion further from what
/// the same caption gives at typical effort, in the direction the requested effort points: it
/// is zero when the request is typical, and it sharpens stilling (`--region X=0`) and scaling.
torch::Tensor guided_velocity(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t, double w,
                              double w_e = 0.0);
/// v_u + w_i (v_c - v_u) with each row's own weight (`w` [B]): a distillation teacher's, asked
/// for the weights its student is trained on.
torch::Tensor guided_velocity(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t,
                              const torch::Tensor& w);

/// Runs DDIM from the noise `z_T`; returns the clean latents of the rows kept (all of them unless
/// `hooks` drops some; possibly none).
torch::Tensor ddim_sample(const NoiseSchedule& schedule, const VelocityModel& model, torch::Tensor z_T,
                          const DdimOptions& opt, DdimHooks* hooks = nullptr);

}  // namespace effort
