#pragma once
// The differentiable effort term (issue 12): at each DDIM step, the predicted clean latents are
// decoded, their joints recovered and their per-region peak and collective measured, all in
// autograd, and the latents are moved toward the requested absolute efforts before DDIM goes on.
// The step is a Gauss-Newton step on the log ratios of measured to requested effort, one
// residual per steered metric (and, for an edit, one for its foot skating past a bound): weight 1
// would zero every residual to first order, so the weight is the fraction of the error removed
// per DDIM step.
#include <torch/torch.h>

#include <vector>

#include "framework/model/conditions.h"
#include "framework/motion/effort_ask.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// Steers one batch of a sampler's predicted clean latents toward each row's requested effort.
class EffortTerm {
 public:
  /// One row's request: its absolute targets, the typical table of its length (errors are
  /// measured with a floor of 5 % of typical, so a region held still has a finite target), the
  /// metrics it steers (the others are left to the model) and its length in latent frames.
  struct Row {
    EffortTable target, typical;
    MetricMask steered;
    int64_t latent_frames = 0;
    /// [G] latent groups the term must not move (an edit keeps them at the input's); empty:
    /// none. Its step is then the least-norm one among the others.
    std::vector<bool> frozen_groups;
    /// The most foot skating (m/frame, as plausibility's foot_skate) the row may have; 0: no
    /// bound. Past it, a residual log((s + f) / (ceiling + f)) joins the row's (f = 5 % of the
    /// ceiling): an edit keeps its feet planted as its input's reconstruction does.
    double skate_ceiling = 0;
    bool steers_any() const;
    /// The row's residuals: its steered metrics, and the skating bound where it has one.
    int steered_count() const;
  };
  /// `mean`/`std` unnormalise the VAE's features; `latent_scale` is the run's latent.yaml scale.
  /// `peak_softness`: region_effort's (sampling.effort_term_peak_softness). `feet`: the foot
  /// joints a row's skate_ceiling bounds (the skeleton's feet_left and feet_right).
  EffortTerm(MotionVae& vae, const NdArray& mean, const NdArray& std, double latent_scale, const Grouping& grouping,
             double weight, double peak_softness = 0, std::vector<int> feet = {});
  /// Gauss-Newton iterations on the last DDIM step's latents: nothing after it corrects what one
  /// linearised step leaves, and that leftover moves with the request (held regions' peaks rank
  /// with the target's scale), while the two extra steps cost about two more steps of the term.
  static constexpr int kFinalIterations = 3;
  /// The latents [N, T', G, C] (scaled, as diffusion sees them) after `iterations` steps toward
  /// `rows[i]` for each row i. Each iteration steps from the one before; past the first, a row's
  /// result is replaced only by an iterate that lowers its error, so it is never worse than
  /// the first step's. Frames past a row's length are left as they are.
  torch::Tensor refine(const torch::Tensor& x0, const std::vector<const Row*>& rows, int iterations = 1) const;
  /// Each row's error: the mean over its residuals (Row::steered_count: the steered metrics'
  /// log((m + f) / (m* + f)), and the skating bound's, 0 within it) of their squares (0 when it
  /// steers none).
  std::vector<double> errors(const torch::Tensor& x0, const std::vector<const Row*>& rows) const;
  /// The same errors [N] in autograd: a training loss on a model's clean estimates (a student's
  /// effort against its condition).
  torch::Tensor row_errors(const torch::Tensor& x0, const std::vector<const Row*>& rows) const;

 private:
  /// The largest step, as the rms of its change to a row's (unit-variance) latents.
  static constexpr double kMaxStepRms = 0.5;
  // log((m + f) / (m* + f)) of rows sharing one length [n, 2G + 1], (peak, collective) per region,
  // 0 where a row does not steer, and last the skating bound's (0 within it, or without one);
  // measured on their latents [n, T', G, C].
  torch::Tensor residuals(const torch::Tensor& latents, const std::vector<const Row*>& rows) const;
  // The same of unnormalised features [n, T, 263] (decoded).
  torch::Tensor measure(const torch::Tensor& features, const std::vector<const Row*>& rows) const;
  /// Rows whose tables do not match the grouping are an internal error.
  void check_rows(const std::vector<const Row*>& rows) const;
  /// The Jacobian [n, K, D] of the `steered` metrics (K of them) of rows of one length at their
  /// latents z [n, T', G, C], and the residuals there [n, K].
  struct Linearised {
    torch::Tensor j, res;
  };
  Linearised jacobian(const torch::Tensor& z, const std::vector<const Row*>& group,
                      const std::vector<int64_t>& steered) const;
  /// One Gauss-Newton step; `start_errors` gets each row's error at x0 (as errors() would).
  torch::Tensor step_once(const torch::Tensor& x0, const std::vector<const Row*>& rows,
                          std::vector<double>& start_errors) const;
  /// The most cotangents carried back through the decoder in one batch (rows x steered metrics).
  static constexpr int64_t kMaxReplicas = 64;
  MotionVae& vae_;
  torch::Tensor mean_, std_;
  double scale_;
  const Grouping& grouping_;
  double weight_;
  double peak_softness_;
  std::vector<int> feet_;
};

}  // namespace effort
