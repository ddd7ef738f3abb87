#include "framework/sampling/effort_term.h"

#include <map>
#include <utility>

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

}  // namespace

int EffortTerm::Row::steered_count() const {
  int n = 0;
  for (const PerMetric<bool>& s : steered) n += (s.peak ? 1 : 0) + (s.collective ? 1 : 0);
  return n + (skate_ceiling > 0 ? 1 : 0);
}

bool EffortTerm::Row::steers_any() const { return steered_count() > 0; }

void EffortTerm::check_rows(const std::vector<const Row*>& rows) const {
  const size_t groups = grouping_.groups.size();
  for (const Row* r : rows) {
    if (r->target.regions.size() != groups || r->typical.regions.size() != groups || r->steered.size() != groups)
      throw Error(ErrorCode::kInternal, "effort term", "target tables do not match the grouping");
    if (r->skate_ceiling > 0 && feet_.empty())
      throw Error(ErrorCode::kInternal, "effort term", "a skating bound without the skeleton's feet");
  }
}

EffortTerm::EffortTerm(MotionVae& vae, const NdArray& mean, const NdArray& std, double latent_scale,
                       const Grouping& grouping, double weight, double peak_softness, std::vector<int> feet)
    : vae_(vae),
      mean_(row_of(mean, "Mean.npy")),
      std_(row_of(std, "Std.npy")),
      scale_(latent_scale),
      grouping_(grouping),
      weight_(weight),
      peak_softness_(peak_softness),
      feet_(std::move(feet)) {}

torch::Tensor EffortTerm::residuals(const torch::Tensor& latents, const std::vector<const Row*>& rows) const {
  phases::Scope phase("effort term: decode and measure");
  return measure(vae_.decode(latents / scale_) * std_ + mean_, rows);
}

torch::Tensor EffortTerm::measure(const torch::Tensor& features, const std::vector<const Row*>& rows) const {
  const size_t groups = grouping_.groups.size();
  // Every row's targets, floors and mask as one [n, G, 2] tensor each: the rows are measured in
  // one set of operations, however many there are.
  std::vector<float> target, floor, mask;
  for (const Row* r : rows) {
    for (size_t g = 0; g < groups; ++g) {
      target.push_back(static_cast<float>(r->target.regions[g].peak));
      target.push_back(static_cast<float>(r->target.regions[g].collective));
      floor.push_back(static_cast<float>(0.05 * r->typical.regions[g].peak));
      floor.push_back(static_cast<float>(0.05 * r->typical.regions[g].collective));
      mask.push_back(r->steered[g].peak ? 1.0f : 0.0f);
      mask.push_back(r->steered[g].collective ? 1.0f : 0.0f);
    }
  }
  const std::vector<int64_t> shape{static_cast<int64_t>(rows.size()), static_cast<int64_t>(groups), 2};
  auto joints = joints_from_features(features);
  auto e = region_effort(joints, grouping_, peak_softness_);
  auto measured = torch::stack({e.peak, e.collective}, 2);  // [n, G, 2]
  auto f = torch::tensor(floor).view(shape);
  auto effort = (torch::log((measured + f) / (torch::tensor(target).view(shape) + f)) * torch::tensor(mask).view(shape))
                    .flatten(1);
  std::vector<float> ceiling;
  bool bounded = false;
  std::vector<float> on;
  for (const Row* r : rows) {
    ceiling.push_back(static_cast<float>(std::max(0.0, r->skate_ceiling)));
    on.push_back(r->skate_ceiling > 0 ? 1.0f : 0.0f);
    bounded = bounded || r->skate_ceiling > 0;
  }
  if (!bounded) return torch::cat({effort, torch::zeros({effort.size(0), 1})}, 1);
  // A one-sided residual: skating under the bound is not pulled up to it.
  auto c = torch::tensor(ceiling);
  auto fs = 0.05 * c + 1e-12;
  auto skate = (torch::log((foot_skate(joints, feet_) + fs) / (c + fs)).clamp_min(0) * torch::tensor(on)).unsqueeze(1);
  return torch::cat({effort, skate}, 1);
}

std::vector<double> EffortTerm::errors(const torch::Tensor& x0, const std::vector<const Row*>& rows) const {
  phases::Scope phase("effort term: check of a final iteration");
  torch::NoGradGuard ng;
  const torch::Tensor e = row_errors(x0, rows).to(torch::kDouble).contiguous();
  return std::vector<double>(e.data_ptr<double>(), e.data_ptr<double>() + e.numel());
}

torch::Tensor EffortTerm::row_errors(const torch::Tensor& x0, const std::vector<const Row*>& rows) const {
  if (static_cast<size_t>(x0.size(0)) != rows.size())
    throw Error(ErrorCode::kInternal, "effort term", "one target per row");
  check_rows(rows);
  if (rows.empty()) return torch::zeros({0}, x0.options());
  std::vector<torch::Tensor> out(rows.size(), torch::zeros({}, x0.options()));
  // Rows of one length are decoded together, never with another row's padding.
  std::map<int64_t, std::vector<int64_t>> by_length;
  for (size_t i = 0; i < rows.size(); ++i)
    if (rows[i]->steers_any()) by_length[rows[i]->latent_frames].push_back(static_cast<int64_t>(i));
  for (const auto& [frames, idx] : by_length) {
    std::vector<const Row*> group;
    for (int64_t i : idx) group.push_back(rows[static_cast<size_t>(i)]);
    const torch::Tensor e =
        residuals(x0.index_select(0, torch::tensor(idx, torch::kLong)).narrow(1, 0, frames), group).pow(2).sum(1);
    for (size_t k = 0; k < idx.size(); ++k)
      out[static_cast<size_t>(idx[k])] = e[static_cast<int64_t>(k)] / group[k]->steered_count();
  }
  return torch::stack(out);
}

torch::Tensor EffortTerm::refine(const torch::Tensor& x0, const std::vector<const Row*>& rows, int iterations) const {
  if (static_cast<size_t>(x0.size(0)) != rows.size())
    throw Error(ErrorCode::kInternal, "effort term", "one target per row");
  if (weight_ <= 0) return x0;
  check_rows(rows);
  std::vector<double> unused;
  auto out = step_once(x0, rows, unused);
  if (iterations <= 1) return out;
  // Past the first, an iteration is kept for a row only where it lowers that row's error: with
  // no DDIM step after it, an overshooting linearisation would otherwise be the final motion.
  // Each step measures its own start, so only the last iteration's result is decoded again.
  std::vector<double> best;
  auto next = step_once(out, rows, best);
  for (int k = 2; k <= iterations; ++k) {
    std::vector<double> e;
    auto after = k < iterations ? step_once(next, rows, e) : torch::Tensor();
    if (k == iterations) e = errors(next, rows);
    for (size_t i = 0; i < rows.size(); ++i)
      if (e[i] < best[i]) out[static_cast<int64_t>(i)] = next[static_cast<int64_t>(i)], best[i] = e[i];
    next = after;
  }
  return out;
}

EffortTerm::Linearised EffortTerm::jacobian(const torch::Tensor& z, const std::vector<const Row*>& group,
                                            const std::vector<int64_t>& steered) const {
  const int64_t n = static_cast<int64_t>(group.size()), K = static_cast<int64_t>(steered.size());
  const int64_t columns = 2 * static_cast<int64_t>(grouping_.groups.size()) + 1;  // measure()'s
  std::vector<const Row*> replicated;
  for (const Row* row : group) replicated.insert(replicated.end(), static_cast<size_t>(K), row);
  // The decoder once, linearised; the measurement (cheap) once per steered metric, replica k
  // summing its residual k, so one backward pass gives each metric's gradient at the decoder's
  // output, and one batched VJP carries them all back to the latents.
  auto lin = vae_.linearise_decoder(z / scale_);
  const int64_t T = lin.output.size(1), F = lin.output.size(2);
  auto fr = (lin.output * std_ + mean_).unsqueeze(1).expand({n, K, T, F}).reshape({n * K, T, F}).requires_grad_(true);
  auto r = measure(fr, replicated);  // [n * K, 2G], 0 where a row does not steer
  std::vector<float> pick(static_cast<size_t>(K * columns), 0.0f);
  for (int64_t k = 0; k < K; ++k) pick[static_cast<size_t>(k * columns + steered[static_cast<size_t>(k)])] = 1;
  Linearised out;
  {
    phases::Scope phase("effort term: the Jacobian's backward");
    torch::Tensor gf;
    {
      phases::Scope measure_phase("effort term: backward through the measurement");
      auto picked = r.view({n, K, columns}) * torch::tensor(pick).view({K, columns});
      gf = torch::autograd::grad({picked.sum()}, {fr})[0].view({n, K, T, F}) * std_;
    }
    phases::Scope vjp_phase("effort term: the decoder's VJP");
    out.j = (lin.vjp(gf.transpose(0, 1)) / scale_).transpose(0, 1).reshape({n, K, -1});
  }
  // The residuals at the start, from each row's first replica.
  out.res = r.detach().view({n, K, columns}).select(1, 0).index_select(1, torch::tensor(steered, torch::kLong));
  return out;
}

torch::Tensor EffortTerm::step_once(const torch::Tensor& x0, const std::vector<const Row*>& rows,
                                    std::vector<double>& start_errors) const {
  phases::Scope phase("effort term: one step");
  torch::AutoGradMode grad(true);
  auto out = x0.clone();
  start_errors.assign(rows.size(), 0.0);
  // Rows of one length are decoded together; a row is never decoded with another row's padding.
  std::map<int64_t, std::vector<int64_t>> by_length;
  for (size_t i = 0; i < rows.size(); ++i)
    if (rows[i]->steers_any()) by_length[rows[i]->latent_frames].push_back(static_cast<int64_t>(i));
  const int64_t metrics = 2 * static_cast<int64_t>(grouping_.groups.size());
  for (const auto& [frames, all] : by_length) {
    // The metrics any of these rows steers, and the skating bound where one has it (column
    // `metrics` of the residuals): one Jacobian row each.
    std::vector<int64_t> steered;
    for (int64_t k = 0; k <= metrics; ++k) {
      bool any = false;
      for (int64_t i : all) {
        const Row& row = *rows[static_cast<size_t>(i)];
        // Column k of the residuals is metric k % 2 of region k / 2 ([n, G, 2] flattened).
        any = any ||
              (k < metrics ? row.steered[static_cast<size_t>(k / 2)][static_cast<int>(k % 2)] : row.skate_ceiling > 0);
      }
      if (any) steered.push_back(k);
    }
    const int64_t K = static_cast<int64_t>(steered.size());
    // Chunks of rows bound the batch of replicas (rows x steered metrics).
    const size_t per_chunk = static_cast<size_t>(std::max<int64_t>(1, kMaxReplicas / K));
    for (size_t c0 = 0; c0 < all.size(); c0 += per_chunk) {
      const std::vector<int64_t> idx(all.begin() + static_cast<std::ptrdiff_t>(c0),
                                     all.begin() + static_cast<std::ptrdiff_t>(std::min(all.size(), c0 + per_chunk)));
      const int64_t n = static_cast<int64_t>(idx.size());
      auto index = torch::tensor(idx, torch::kLong);
      auto z = x0.index_select(0, index).narrow(1, 0, frames).detach();
      std::vector<const Row*> group;
      for (int64_t i : idx) group.push_back(rows[static_cast<size_t>(i)]);
      auto [j, res] = jacobian(z, group, steered);
      phases::Scope solve_phase("effort term: Gauss-Newton solve");
      {
        auto e = res.pow(2).sum(1).to(torch::kDouble);
        for (int64_t k = 0; k < n; ++k)
          start_errors[static_cast<size_t>(idx[static_cast<size_t>(k)])] =
              e[k].item<double>() / group[static_cast<size_t>(k)]->steered_count();
      }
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
      auto coef = torch::linalg_solve(gram, res.unsqueeze(2));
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
  }
  return out;
}

}  // namespace effort
