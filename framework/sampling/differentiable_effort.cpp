#include "framework/sampling/differentiable_effort.h"

#include <vector>

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"

namespace effort {

torch::Tensor joints_from_features(const torch::Tensor& f, int J) {
  const hml::Layout L{J};
  if (f.dim() != 2 || f.size(1) != L.dim() || f.size(0) < 1)
    throw Error(ErrorCode::kInternal, "joints_from_features", "expected [T, " + std::to_string(L.dim()) + "] features");
  const int64_t T = f.size(0);
  using torch::indexing::Slice;
  // The heading at frame t integrates the angular velocities of the frames before it; the
  // quaternion (cos a, 0, sin a, 0) of the reference turns by 2a about +y.
  auto zero = torch::zeros({1}, f.options());
  auto angle = torch::cat({zero, torch::cumsum(f.index({Slice(0, T - 1), 0}), 0)});
  auto c = torch::cos(2 * angle), s = torch::sin(2 * angle);
  // The inverse heading rotation: x' = x c - z s, z' = x s + z c.
  auto turn_x = [&](const torch::Tensor& x, const torch::Tensor& z, const torch::Tensor& cc, const torch::Tensor& ss) {
    return x * cc - z * ss;
  };
  auto turn_z = [&](const torch::Tensor& x, const torch::Tensor& z, const torch::Tensor& cc, const torch::Tensor& ss) {
    return x * ss + z * cc;
  };
  // Frame t's root moves by frame t-1's velocity, turned by frame t's heading.
  auto vx = f.index({Slice(0, T - 1), 1}), vz = f.index({Slice(0, T - 1), 2});
  auto c1 = c.index({Slice(1, T)}), s1 = s.index({Slice(1, T)});
  auto root_x = torch::cat({zero, torch::cumsum(turn_x(vx, vz, c1, s1), 0)});
  auto root_z = torch::cat({zero, torch::cumsum(turn_z(vx, vz, c1, s1), 0)});
  auto root_y = f.index({Slice(), 3});
  auto ric = f.index({Slice(), Slice(L.ric(), L.ric() + 3 * (J - 1))}).view({T, J - 1, 3});
  auto cc = c.unsqueeze(1), ss = s.unsqueeze(1);
  auto px = turn_x(ric.select(2, 0), ric.select(2, 2), cc, ss) + root_x.unsqueeze(1);
  auto pz = turn_z(ric.select(2, 0), ric.select(2, 2), cc, ss) + root_z.unsqueeze(1);
  auto rest = torch::stack({px, ric.select(2, 1), pz}, 2);             // [T, J-1, 3]
  auto root = torch::stack({root_x, root_y, root_z}, 1).unsqueeze(1);  // [T, 1, 3]
  return torch::cat({root, rest}, 1);
}

RegionEffortTensors region_effort(const torch::Tensor& j, const Grouping& g, double peak_softness) {
  if (j.dim() != 3 || j.size(0) < 2 || j.size(2) != 3)
    throw Error(ErrorCode::kInternal, "region_effort", "expected joints [T >= 2, J, 3]");
  const int64_t J = j.size(1), G = static_cast<int64_t>(g.groups.size());
  // Each region's mean over its joints, as one [J, G] averaging matrix (filled on the host:
  // this runs at every DDIM step).
  std::vector<float> average(static_cast<size_t>(J * G), 0.0f);
  for (int64_t k = 0; k < G; ++k) {
    const auto& joints = g.groups[static_cast<size_t>(k)];
    for (int n : joints) {
      if (n >= J)
        throw Error("grouping '" + g.name + "' uses joint " + std::to_string(n) + " but the motion has " +
                    std::to_string(J) + " joints");
      average[static_cast<size_t>(n * G + k)] = 1.0f / static_cast<float>(joints.size());
    }
  }
  using torch::indexing::Slice;
  auto step = j.index({Slice(1, torch::indexing::None)}) - j.index({Slice(0, -1)});
  // The small constant keeps the gradient finite where a joint stands still.
  auto displacement = torch::sqrt(step.pow(2).sum(-1) + 1e-12);                                     // [T-1, J]
  auto per_region = torch::matmul(displacement, torch::tensor(average, j.options()).view({J, G}));  // [T-1, G]
  auto peak = std::get<0>(per_region.max(0));
  if (peak_softness > 0) {
    auto tau = (peak_softness * peak.detach()).clamp_min(1e-6);
    auto soft = tau * torch::logsumexp(per_region / tau, 0);
    peak = peak.detach() + (soft - soft.detach());  // the value of the max, the gradient of the soft max
  }
  return {peak, per_region.sum(0)};
}

}  // namespace effort
