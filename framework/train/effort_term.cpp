#include "framework/train/effort_term.h"

#include <map>

#include "framework/core/error.h"
#include "framework/model/differentiable_effort.h"
#include "framework/motion/humanml3d.h"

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

EffortTerm::EffortTerm(MotionVae& vae, const NdArray& mean, const NdArray& std, double latent_scale, const Grouping& grouping, double weight)
    : vae_(vae), mean_(row_of(mean, "Mean.npy")), std_(row_of(std, "Std.npy")), scale_(latent_scale), grouping_(grouping), weight_(weight) {}

torch::Tensor EffortTerm::row_errors(const torch::Tensor& latents, const std::vector<const Row*>& rows) const {
  auto features = vae_.decode(latents / scale_) * std_ + mean_;  // [n, T, 263]
  std::vector<torch::Tensor> out;
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = *rows[i];
    const size_t groups = grouping_.groups.size();
    if (r.target.regions.size() != groups || r.typical.regions.size() != groups || r.steered.size() != 2 * groups)
      throw Error(ErrorCode::kInternal, "effort term", "target tables do not match the grouping");
    auto e = region_effort(joints_from_features(features[static_cast<int64_t>(i)]), grouping_);
    std::vector<float> mask(2 * groups);
    for (size_t k = 0; k < mask.size(); ++k) mask[k] = r.steered[k] ? 1.0f : 0.0f;
    auto steered = torch::tensor(mask).view({static_cast<int64_t>(groups), 2});
    auto err = [&](const torch::Tensor& m, bool peak) {
      auto floor = 0.05 * metric(r.typical, peak);
      return torch::log((m + floor) / (metric(r.target, peak) + floor)).pow(2) * steered.select(1, peak ? 0 : 1);
    };
    out.push_back((err(e.peak, true).sum() + err(e.collective, false).sum()) / std::max(1.0f, steered.sum().item<float>()));
  }
  return torch::stack(out);
}

std::vector<double> EffortTerm::errors(const torch::Tensor& x0, const std::vector<const Row*>& rows) const {
  torch::NoGradGuard ng;
  std::vector<double> out;
  for (size_t i = 0; i < rows.size(); ++i)
    out.push_back(!rows[i]->steers_any() ? 0.0 : row_errors(x0.narrow(0, static_cast<int64_t>(i), 1).narrow(1, 0, rows[i]->latent_frames), {rows[i]}).item<double>());
  return out;
}

torch::Tensor EffortTerm::refine(const torch::Tensor& x0, const std::vector<const Row*>& rows) const {
  if (static_cast<size_t>(x0.size(0)) != rows.size()) throw Error(ErrorCode::kInternal, "effort term", "one target per row");
  if (weight_ <= 0) return x0;
  torch::AutoGradMode grad(true);
  auto out = x0.clone();
  // Rows of one length are decoded together; a row is never decoded with another row's padding.
  std::map<int64_t, std::vector<int64_t>> by_length;
  for (size_t i = 0; i < rows.size(); ++i)
    if (rows[i]->steers_any()) by_length[rows[i]->latent_frames].push_back(static_cast<int64_t>(i));
  for (const auto& [frames, idx] : by_length) {
    auto index = torch::tensor(idx, torch::kLong);
    auto z = x0.index_select(0, index).narrow(1, 0, frames).detach().requires_grad_(true);
    std::vector<const Row*> group;
    for (int64_t i : idx) group.push_back(rows[static_cast<size_t>(i)]);
    auto err = row_errors(z, group);
    // Rows are independent, so the gradient of the sum is each row's own gradient.
    auto g = torch::autograd::grad({err.sum()}, {z})[0];
    auto norm2 = g.pow(2).flatten(1).sum(1).clamp_min(1e-20);
    auto step = (weight_ * err.detach() / norm2).view({-1, 1, 1, 1}) * g;
    torch::NoGradGuard ng;
    for (size_t k = 0; k < idx.size(); ++k)
      out[idx[k]].narrow(0, 0, frames).sub_(step[static_cast<int64_t>(k)]);
  }
  return out;
}

}  // namespace effort
