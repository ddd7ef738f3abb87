#include "framework/diffusion/noise_schedule.h"

#include <cmath>

#include "framework/core/error.h"

namespace effort {

NoiseSchedule::NoiseSchedule(int steps, double beta_start, double beta_end, const std::string& kind) {
  if (steps < 2 || steps > 100000)
    throw Error("noise schedule: steps must be in [2, 100000], got " + std::to_string(steps));
  if (!(beta_start > 0) || !(beta_end < 1) || !(beta_start < beta_end))
    throw Error("noise schedule: need 0 < beta_start < beta_end < 1");
  betas_.resize(steps);
  for (int i = 0; i < steps; ++i) {
    double f = static_cast<double>(i) / (steps - 1);
    if (kind == "scaled_linear") {
      double s = std::sqrt(beta_start) + f * (std::sqrt(beta_end) - std::sqrt(beta_start));
      betas_[i] = s * s;
    } else if (kind == "linear") {
      betas_[i] = beta_start + f * (beta_end - beta_start);
    } else {
      throw Error("noise schedule: unknown kind '" + kind + "' (scaled_linear, linear)");
    }
  }
  double prod = 1;
  for (double b : betas_) {
    prod *= 1 - b;
    alpha_bar_.push_back(prod);
    alpha_.push_back(std::sqrt(prod));
    sigma_.push_back(std::sqrt(1 - prod));
  }
}

double NoiseSchedule::alpha(int t) const { return alpha_.at(t); }
double NoiseSchedule::sigma(int t) const { return sigma_.at(t); }

torch::Tensor NoiseSchedule::gather(const std::vector<double>& table, const torch::Tensor& t,
                                    const torch::Tensor& like) const {
  if (t.dim() != 1 || t.size(0) != like.size(0)) throw Error("noise schedule: expected one timestep per batch element");
  auto idx = t.to(torch::kLong).cpu();
  auto mn = idx.min().item<int64_t>(), mx = idx.max().item<int64_t>();
  if (mn < 0 || mx >= steps())
    throw Error("noise schedule: timestep out of range [0, " + std::to_string(steps() - 1) + "]");
  auto values =
      torch::from_blob(const_cast<double*>(table.data()), {static_cast<int64_t>(table.size())}, torch::kFloat64);
  std::vector<int64_t> shape(like.dim(), 1);
  shape[0] = like.size(0);
  return values.index_select(0, idx).to(like.dtype()).to(like.device()).view(shape);
}

torch::Tensor NoiseSchedule::add_noise(const torch::Tensor& x, const torch::Tensor& eps, const torch::Tensor& t) const {
  return gather(alpha_, t, x) * x + gather(sigma_, t, x) * eps;
}

torch::Tensor NoiseSchedule::v_target(const torch::Tensor& x, const torch::Tensor& eps, const torch::Tensor& t) const {
  return gather(alpha_, t, x) * eps - gather(sigma_, t, x) * x;
}

torch::Tensor NoiseSchedule::x0_from_v(const torch::Tensor& x_t, const torch::Tensor& v, const torch::Tensor& t) const {
  return gather(alpha_, t, x_t) * x_t - gather(sigma_, t, x_t) * v;
}

torch::Tensor NoiseSchedule::eps_from_v(const torch::Tensor& x_t, const torch::Tensor& v,
                                        const torch::Tensor& t) const {
  return gather(sigma_, t, x_t) * x_t + gather(alpha_, t, x_t) * v;
}

}  // namespace effort
