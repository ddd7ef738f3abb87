#include "framework/diffusion/ddim_sampler.h"

#include "framework/core/error.h"

namespace effort {

std::vector<int> ddim_timesteps(int train_steps, int sample_steps) {
  if (sample_steps < 1 || sample_steps > train_steps)
    throw Error("DDIM: steps must be in [1, " + std::to_string(train_steps) + "], got " + std::to_string(sample_steps));
  int stride = train_steps / sample_steps;
  std::vector<int> ts;
  for (int i = sample_steps - 1; i >= 0; --i) ts.push_back(i * stride);
  return ts;
}

torch::Tensor guided_velocity(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t, double w) {
  const int64_t b = z.size(0);
  if (w == 1.0) return model(z, t, torch::zeros({b}, torch::kBool));
  auto drop = torch::cat({torch::zeros({b}, torch::kBool), torch::ones({b}, torch::kBool)});
  auto v = model(torch::cat({z, z}), torch::cat({t, t}), drop);
  if (v.size(0) != 2 * b) throw Error(ErrorCode::kInternal, "", "guided_velocity: model returned the wrong batch size");
  auto v_c = v.narrow(0, 0, b), v_u = v.narrow(0, b, b);
  return v_u + w * (v_c - v_u);
}

torch::Tensor ddim_sample(const NoiseSchedule& schedule, const VelocityModel& model, torch::Tensor z, const DdimOptions& opt) {
  torch::NoGradGuard no_grad;
  auto ts = ddim_timesteps(schedule.steps(), opt.steps);
  const int64_t b = z.size(0);
  for (size_t i = 0; i < ts.size(); ++i) {
    auto t = torch::full({b}, ts[i], torch::kLong);
    auto v = guided_velocity(model, z, t, opt.guidance);
    auto x0 = schedule.x0_from_v(z, v, t);
    auto eps = schedule.eps_from_v(z, v, t);
    if (i + 1 < ts.size()) {
      int prev = ts[i + 1];
      z = schedule.alpha(prev) * x0 + schedule.sigma(prev) * eps;
    } else {
      z = x0;
    }
    if (opt.on_step && !opt.on_step(static_cast<int>(i) + 1, static_cast<int>(ts.size())))
      throw Error("DDIM sampling cancelled after step " + std::to_string(i + 1));
  }
  return z;
}

}  // namespace effort
