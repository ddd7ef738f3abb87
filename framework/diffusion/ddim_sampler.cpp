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

torch::Tensor guided_velocity(const VelocityModel& model, const torch::Tensor& z, const torch::Tensor& t, double w,
                              double w_e) {
  const int64_t b = z.size(0);
  std::vector<Branch> branches{Branch::kConditional};
  if (w != 1.0) branches.push_back(Branch::kNoText);
  if (w_e != 0.0) branches.push_back(Branch::kReferenceEffort);
  const int64_t k = static_cast<int64_t>(branches.size());
  std::vector<Branch> rows;
  for (Branch br : branches) rows.insert(rows.end(), static_cast<size_t>(b), br);
  std::vector<int64_t> reps(static_cast<size_t>(z.dim()), 1);
  reps[0] = k;
  auto v = model(k == 1 ? z : z.repeat(reps), k == 1 ? t : t.repeat({k}), rows);
  if (v.size(0) != k * b) throw Error(ErrorCode::kInternal, "", "guided_velocity: model returned the wrong batch size");
  auto branch = [&](Branch br) {
    for (int64_t i = 0; i < k; ++i)
      if (branches[static_cast<size_t>(i)] == br) return v.narrow(0, i * b, b);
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

torch::Tensor ddim_sample(const NoiseSchedule& schedule, const VelocityModel& model, torch::Tensor z,
                          const DdimOptions& opt, DdimHooks* hooks) {
  torch::NoGradGuard no_grad;
  DdimHooks none;
  DdimHooks& h = hooks ? *hooks : none;
  auto all = ddim_timesteps(schedule.steps(), opt.steps);
  if (opt.skip_steps < 0 || opt.skip_steps >= static_cast<int>(all.size()))
    throw Error(ErrorCode::kInternal, "", "ddim_sample: skip_steps must leave at least one step");
  const std::vector<int> ts(all.begin() + opt.skip_steps, all.end());
  const int run = static_cast<int>(ts.size());
  for (size_t i = 0; i < ts.size(); ++i) {
    const int step = static_cast<int>(i) + 1;
    auto t = torch::full({z.size(0)}, ts[i], torch::kLong);
    auto v = guided_velocity(model, z, t, opt.guidance, opt.effort_guidance);
    auto x0 = schedule.x0_from_v(z, v, t);
    auto eps = schedule.eps_from_v(z, v, t);
    // The model's noise estimate stays: only the clean part of the next latent is steered.
    x0 = h.refine_x0(x0, step, run);
    const int next = i + 1 < ts.size() ? ts[i + 1] : -1;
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
