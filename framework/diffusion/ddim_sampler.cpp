#include "framework/diffusion/ddim_sampler.h"

#include <cmath>

#include "framework/core/error.h"
#include "framework/diffusion/consistency.h"

namespace effort {

std::vector<int> ddim_timesteps(int train_steps, int sample_steps) {
  if (sample_steps < 1 || sample_steps > train_steps)
    throw Error("DDIM: steps must be in [1, " + std::to_string(train_steps) + "], got " + std::to_string(sample_steps));
  int stride = train_steps / sample_steps;
  std::vector<int> ts;
  for (int i = sample_steps - 1; i >= 0; --i) ts.push_back(i * stride);
  return ts;
}

std::vector<int> sampler_timesteps(int train_steps, const DdimOptions& opt) {
  return opt.consistency ? consistency_timesteps(train_steps, opt.consistency_skip, opt.steps)
                         : ddim_timesteps(train_steps, opt.steps);
}

namespace {

/// One forward pass over the rows of every branch; the branches' velocities in their order.
std::vector<torch::Tensor> branch_velocities(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t,
                                             const std::vector<Branch>& branches) {
  const int64_t b = z.size(0), k = static_cast<int64_t>(branches.size());
  std::vector<Branch> rows;
  for (Branch br : branches) rows.insert(rows.end(), static_cast<size_t>(b), br);
  std::vector<int64_t> reps(static_cast<size_t>(z.dim()), 1);
  reps[0] = k;
  auto v = model(k == 1 ? z : z.repeat(reps), k == 1 ? t : t.repeat({k}), rows);
  if (v.size(0) != k * b) throw Error(ErrorCode::kInternal, "", "guided_velocity: model returned the wrong batch size");
  std::vector<torch::Tensor> out;
  for (int64_t i = 0; i < k; ++i) out.push_back(v.narrow(0, i * b, b));
  return out;
}

}  // namespace

torch::Tensor guided_velocity(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t, double w,
                              double w_e) {
  std::vector<Branch> branches{Branch::kConditional};
  if (w != 1.0) branches.push_back(Branch::kNoText);
  if (w_e != 0.0) branches.push_back(Branch::kReferenceEffort);
  const std::vector<torch::Tensor> v = branch_velocities(model, z, t, branches);
  auto branch = [&](Branch br) {
    for (size_t i = 0; i < branches.size(); ++i)
      if (branches[i] == br) return v[i];
    return torch::Tensor();
  };
  auto v_c = branch(Branch::kConditional), out = v_c;
  if (w != 1.0) {
    auto v_u = branch(Branch::kNoText);
    out = v_u + w * (v_c - v_u);
  }
  if (w_e != 0.0) out = out + w_e * (v_c - branch(Branch::kReferenceEffort));
  return out;
}

torch::Tensor guided_velocity(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t,
                              const torch::Tensor& w) {
  const std::vector<torch::Tensor> v = branch_velocities(model, z, t, {Branch::kConditional, Branch::kNoText});
  std::vector<int64_t> shape(static_cast<size_t>(z.dim()), 1);
  shape[0] = z.size(0);
  return v[1] + w.to(v[0].dtype()).view(shape) * (v[0] - v[1]);
}

torch::Tensor ddim_sample(const NoiseSchedule& schedule, const VelocityModel& model, torch::Tensor z,
                          const DdimOptions& opt, DdimHooks* hooks) {
  torch::NoGradGuard no_grad;
  DdimHooks none;
  DdimHooks& h = hooks ? *hooks : none;
  auto all = sampler_timesteps(schedule.steps(), opt);
  if (opt.skip_steps < 0 || opt.skip_steps >= static_cast<int>(all.size()))
    throw Error(ErrorCode::kInternal, "", "ddim_sample: skip_steps must leave at least one step");
  const std::vector<int> ts(all.begin() + opt.skip_steps, all.end());
  const int run = static_cast<int>(ts.size());
  for (size_t i = 0; i < ts.size(); ++i) {
    const int step = static_cast<int>(i) + 1;
    auto t = torch::full({z.size(0)}, ts[i], torch::kLong);
    const int next = i + 1 < ts.size() ? ts[i + 1] : -1;
    torch::Tensor x0, eps;
    if (opt.consistency) {
      x0 = consistency_output(schedule, z, branch_velocities(model, z, t, {Branch::kConditional})[0], t);
      if (next >= 0) {
        eps = h.fresh_noise(step, z);
        const double gamma = opt.consistency_noise;
        if (gamma < 1) {
          const torch::Tensor own = (z - schedule.alpha(ts[i]) * x0) / schedule.sigma(ts[i]);
          eps = gamma * eps + std::sqrt(1 - gamma * gamma) * own;
        }
      }
    } else {
      auto v = guided_velocity(model, z, t, opt.guidance, opt.effort_guidance);
      x0 = schedule.x0_from_v(z, v, t);
      eps = schedule.eps_from_v(z, v, t);
    }
    // The model's noise estimate stays: only the clean part of the next latent is steered.
    x0 = h.refine_x0(x0, step, run);
    z = next >= 0 ? schedule.alpha(next) * x0 + schedule.sigma(next) * eps : x0;
    z = h.constrain(z, next);
    const std::vector<bool> keep = h.keep(step, run, z.size(0));
    if (keep.size() != static_cast<size_t>(z.size(0)))
      throw Error(ErrorCode::kInternal, "", "ddim_sample: keep returned the wrong size");
    std::vector<int64_t> rows;
    for (size_t r = 0; r < keep.size(); ++r)
      if (keep[r]) rows.push_back(static_cast<int64_t>(r));
    if (rows.size() != keep.size()) z = z.index_select(0, torch::tensor(rows, torch::kLong));
    if (rows.empty()) return z;
  }
  return z;
}

}  // namespace effort
