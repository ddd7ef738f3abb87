#pragma once
// The diffusion noise schedule of the paper: 1000 steps, scaled-linear betas 0.00085 -> 0.012,
// v-prediction (Salimans & Ho 2022): v = alpha_t * eps - sigma_t * x, with alpha_t = sqrt(abar_t)
// and sigma_t = sqrt(1 - abar_t).
#include <torch/torch.h>

#include <vector>

namespace effort {

/// Precomputed schedule quantities, in double precision on the CPU.
class NoiseSchedule {
 public:
  /// `kind` is "scaled_linear" (sqrt-linear, as Stable Diffusion and SALAD) or "linear".
  NoiseSchedule(int steps = 1000, double beta_start = 0.00085, double beta_end = 0.012,
                const std::string& kind = "scaled_linear");

  int steps() const { return static_cast<int>(betas_.size()); }
  double beta(int t) const { return betas_.at(t); }
  double alpha_bar(int t) const { return alpha_bar_.at(t); }
  double alpha(int t) const;  // sqrt(abar_t)
  double sigma(int t) const;  // sqrt(1 - abar_t)

  /// x_t = alpha_t x + sigma_t eps, with one timestep per batch element (t: int64 [B]).
  torch::Tensor add_noise(const torch::Tensor& x, const torch::Tensor& eps, const torch::Tensor& t) const;
  torch::Tensor v_target(const torch::Tensor& x, const torch::Tensor& eps, const torch::Tensor& t) const;
  /// The clean sample and the noise implied by a v prediction at x_t.
  torch::Tensor x0_from_v(const torch::Tensor& x_t, const torch::Tensor& v, const torch::Tensor& t) const;
  torch::Tensor eps_from_v(const torch::Tensor& x_t, const torch::Tensor& v, const torch::Tensor& t) const;

 private:
  /// alpha_t (or sigma_t) per batch element, shaped to broadcast against `like`.
  torch::Tensor gather(const std::vector<double>& table, const torch::Tensor& t, const torch::Tensor& like) const;
  std::vector<double> betas_, alpha_bar_, alpha_, sigma_;
};

}  // namespace effort
