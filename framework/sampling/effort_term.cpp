#include "framework/sampling/effort_term.h"

#include <map>

#include "framework/core/error.h"
#include "framework/core/phase_timer.h"
#include "framework/motion/humanml3d.h"
#include "framework/sampling/differentiable_effort.h"

namespace effort {
namespace {

torch::Tensor row_of(const NdArray& a, const char* what) {
  if (a.size() != static_cast<size_t>(hml::kFeatureDim)) throw Error(ErrorCode::kInternal, what, "expected 263 values");
  return torch::tensor(std::vector<float>(a.data.begin(), a.data.end()));
}

torch::Tensor metric(const EffortTable& t, bool peak) {
  std::vector<float> v;
  for (const auto& r : t.regions) v.push_back(static_cast<float>(peak ? r.peak : r.collective));
  return torch::tensor(v);
}

}  // namespace

bool EffortTerm::Row::steers_any() const {
  for (bool s : steered)
    if (s) return true;
  return false;
}

EffortTerm::EffortTerm(MotionVae& vae, const NdArray& mean, const NdArray& std, double latent_scale,
                       const Grouping& grouping, double weight, double peak_softness)
    : vae_(vae),
      mean_(row_of(mean, "Mean.npy")),
      std_(row_of(std, "Std.npy")),
      scale_(latent_scale),
      grouping_(grouping),
      weight_(weight),
      peak_softness_(peak_softness) {}

torch::Tensor EffortTerm::residuals(const torch::Tensor& latents, const std::vector<const Row*>& rows) const {
  phases::Scope phase("effort term: decode and measure");
  auto features = vae_.decode(latents / scale_) * std_ + mean_;  // [n, T, 263]
  const size_t groups = grouping_.groups.size();
  std::vector<torch::Tensor> out;
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = *rows[i];
    if (r.target.regions.size() != groups || r.typical.regions.size() != groups || r.steered.size() != 2 * groups)
      throw Error(ErrorCode::kInternal, "effort term", "target tables do not match the grouping");
    auto e = region_effort(joints_from_features(features[static_cast<int64_t>(i)]), grouping_, peak_softness_);
    std::vector<float> mask(2 * groups);
    for (size_t k = 0; k < mask.size(); ++k) mask[k] = r.steered[k] ? 1.0f : 0.0f;
    auto floor = 0.05 * torch::stack({metric(r.typical, true), metric(r.typical, false)}, 1);  // [G, 2]
    auto target = torch::stack({metric(r.target, true), metric(r.target, false)}, 1);
    auto measured = torch::stack({e.peak, e.collective}, 1);
    out.push_back((torch::log((measured + floor) / (target + floor)) *
                   torch::tensor(mask).view({static_cast<int64_t>(groups), 2}))
                      .flatten());
  }
  return torch::stack(out);
}

std::vector<double> EffortTerm::errors(const torch::Tensor& x0, const std::vector<const Row*>& rows) const {
  phases::Scope phase("effort term: check of a final iteration");
  torch::NoGradGuard ng;
  std::vector<double> out;
  for (size_t i = 0; i < rows.size(); ++i) {
    double named = 0;
    for (bool s : rows[i]->steered) named += s ? 1 : 0;
    if (named == 0) {
      out.push_back(0);
      continue;
    }
    auto r = residuals(x0.narrow(0, static_cast<int64_t>(i), 1).narrow(1, 0, rows[i]->latent_frames), {rows[i]});
    out.push_back(r.pow(2).sum().item<double>() / named);
  }
  return out;
}

torch::Tensor EffortTerm::refine(const torch::Tensor& x0, const std::vector<const Row*>& rows, int iterations) const {
  if (static_cast<size_t>(x0.size(0)) != rows.size())
    throw Error(ErrorCode::kInternal, "effort term", "one target per row");
  if (weight_ <= 0) return x0;
  auto out = step_once(x0, rows);
  if (iterations <= 1) return out;
  // Past the first, an iteration is kept for a row only where it lowers that row's error: with
  // no DDIM step after it, an overshooting linearisation would otherwise be the final motion.
  auto best = errors(out, rows);
  for (int k = 1; k < iterations; ++k) {
    auto next = step_once(out, rows);
    auto e = errors(next, rows);
    for (size_t i = 0; i < rows.size(); ++i)
      if (e[i] < best[i]) out[static_cast<int64_t>(i)] = next[static_cast<int64_t>(i)], best[i] = e[i];
  }
  return out;
}

torch::Tensor EffortTerm::step_once(const torch::Tensor& x0, const std::vector<const Row*>& rows) const {
  phases::Scope phase("effort term: one step");
  torch::AutoGradMode grad(true);
  auto out = x0.clone();
  // Rows of one length are decoded together; a row is never decoded with another row's padding.
  std::map<int64_t, std::vector<int64_t>> by_length;
  for (size_t i = 0; i < rows.size(); ++i)
    if (rows[i]->steers_any()) by_length[rows[i]->latent_frames].push_back(static_cast<int64_t>(i));
  const int64_t metrics = 2 * static_cast<int64_t>(grouping_.groups.size());
  for (const auto& [frames, idx] : by_length) {
    const int64_t n = static_cast<int64_t>(idx.size());
    auto index = torch::tensor(idx, torch::kLong);
    auto z = x0.index_select(0, index).narrow(1, 0, frames).detach().requires_grad_(true);
    std::vector<const Row*> group;
    for (int64_t i : idx) group.push_back(rows[static_cast<size_t>(i)]);
    auto r = residuals(z, group);  // [n, 2G], 0 where a row does not steer
    // One Jacobian row per metric that any row steers: rows are independent, so the gradient of
    // a sum over rows is each row's own gradient.
    std::vector<torch::Tensor> jac, res;
    for (int64_t k = 0; k < metrics; ++k) {
      bool any = false;
      for (const Row* row : group) any = any || row->steered[static_cast<size_t>(k)];
      if (!any) continue;
      phases::Scope phase("effort term: one metric's backward");
      jac.push_back(
          torch::autograd::grad({r.select(1, k).sum()}, {z}, /*grad_outputs=*/{}, /*retain_graph=*/true)[0].flatten(1));
      res.push_back(r.select(1, k).detach());
    }
    phases::Scope solve_phase("effort term: Gauss-Newton solve");
    auto j = torch::stack(jac, 1);  // [n, K, D]
    // Frozen latent groups take no part in the step: their Jacobian columns are zero.
    bool frozen = false;
    for (const Row* row : group)
      for (bool f : row->frozen_groups) frozen = frozen || f;
    auto free_elements = torch::full({n}, static_cast<double>(z[0].numel()), torch::kDouble);
    if (frozen) {
      auto free = torch::ones({n, 1, frames, z.size(2), z.size(3)});
      for (int64_t k = 0; k < n; ++k)
        for (size_t g = 0; g < group[static_cast<size_t>(k)]->frozen_groups.size(); ++g)
          if (group[static_cast<size_t>(k)]->frozen_groups[g]) free[k].select(2, static_cast<int64_t>(g)).zero_();
      j = j * free.flatten(2);
      free_elements = free.flatten(1).sum(1).to(torch::kDouble);
    }
    auto gram = torch::matmul(j, j.transpose(1, 2));  // [n, K, K]
    auto ridge =
        1e-4 * gram.diagonal(0, 1, 2).amax(1).clamp_min(1e-30);  // near-dependent and unsteered rows stay solvable
    gram = gram + ridge.view({n, 1, 1}) * torch::eye(gram.size(1)).unsqueeze(0);
    // The least-norm Gauss-Newton step that zeroes every steered residual to first order.
    auto coef = torch::linalg_solve(gram, torch::stack(res, 1).unsqueeze(2));
    auto step = weight_ * torch::matmul(j.transpose(1, 2), coef).squeeze(2);  // [n, D]
    // A trust region: no step moves the latents by more than kMaxStepRms (rms over the row),
    // where the metrics hardly respond and the linear model would ask for a leap.
    // In double: a near-singular solve can ask for a step whose square overflows a float.
    // Over the elements the step may move: frozen groups' zeros would loosen the trust region.
    auto rms = (step.to(torch::kDouble).pow(2).sum(1) / free_elements.clamp_min(1)).sqrt();
    auto finite = torch::isfinite(step).all(1);
    step = torch::where(finite.unsqueeze(1),
                        step * (kMaxStepRms / rms.clamp_min(kMaxStepRms)).to(step.dtype()).unsqueeze(1),
                        torch::zeros_like(step));
    torch::NoGradGuard ng;
    step = step.view(z.sizes());
    for (int64_t k = 0; k < n; ++k) out[idx[static_cast<size_t>(k)]].narrow(0, 0, frames).sub_(step[k]);
  }
  return out;
}

}  // namespace effort
