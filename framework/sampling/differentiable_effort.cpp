#include "framework/sampling/differentiable_effort.h"

#include <vector>

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"

namespace effort {
namespace {

// [B, T, 263] -> [B, T, J, 3]: time is dimension 1, so that the effort term measures every row
// (and every replica of a row) in one set of operations.
torch::Tensor joints_batched(const torch::Tensor& f, int J) {
  const hml::Layout L{J};
  const int64_t B = f.size(0), T = f.size(1);
  using torch::indexing::Slice;
  // The heading at frame t integrates the angular velocities of the frames before it; the
  // quaternion (cos a, 0, sin a, 0) of the reference turns by 2a about +y.
  auto zero = torch::zeros({B, 1}, f.options());
  auto angle = torch::cat({zero, torch::cumsum(f.index({Slice(), Slice(0, T - 1), 0}), 1)}, 1);  // [B, T]
  auto c = torch::cos(2 * angle), s = torch::sin(2 * angle);
  // The inverse heading rotation: x' = x c - z s, z' = x s + z c.
  auto turn_x = [](const torch::Tensor& x, const torch::Tensor& z, const torch::Tensor& cc, const torch::Tensor& ss) {
    return x * cc - z * ss;
  };
  auto turn_z = [](const torch::Tensor& x, const torch::Tensor& z, const torch::Tensor& cc, const torch::Tensor& ss) {
    return x * ss + z * cc;
  };
  // Frame t's root moves by frame t-1's velocity, turned by frame t's heading.
  auto vx = f.index({Slice(), Slice(0, T - 1), 1}), vz = f.index({Slice(), Slice(0, T - 1), 2});
  auto c1 = c.index({Slice(), Slice(1, T)}), s1 = s.index({Slice(), Slice(1, T)});
  auto root_x = torch::cat({zero, torch::cumsum(turn_x(vx, vz, c1, s1), 1)}, 1);
  auto root_z = torch::cat({zero, torch::cumsum(turn_z(vx, vz, c1, s1), 1)}, 1);
  auto root_y = f.index({Slice(), Slice(), 3});
  auto ric = f.index({Slice(), Slice(), Slice(L.ric(), L.ric() + 3 * (J - 1))}).view({B, T, J - 1, 3});
  auto cc = c.unsqueeze(2), ss = s.unsqueeze(2);
  auto px = turn_x(ric.select(3, 0), ric.select(3, 2), cc, ss) + root_x.unsqueeze(2);
  auto pz = turn_z(ric.select(3, 0), ric.select(3, 2), cc, ss) + root_z.unsqueeze(2);
  auto rest = torch::stack({px, ric.select(3, 1), pz}, 3);             // [B, T, J-1, 3]
  auto root = torch::stack({root_x, root_y, root_z}, 2).unsqueeze(2);  // [B, T, 1, 3]
  return torch::cat({root, rest}, 2);
}

}  // namespace

torch::Tensor joints_from_features(const torch::Tensor& f, int J) {
  const hml::Layout L{J};
  const bool single = f.dim() == 2;
  if ((f.dim() != 2 && f.dim() != 3) || f.size(-1) != L.dim() || f.size(-2) < 1)
    throw Error(ErrorCode::kInternal, "joints_from_features",
                "expected [T, " + std::to_string(L.dim()) + "] or [B, T, " + std::to_string(L.dim()) + "] features");
  auto j = joints_batched(single ? f.unsqueeze(0) : f, J);
  return single ? j.squeeze(0) : j;
}

RegionEffortTensors region_effort(const torch::Tensor& joints, const Grouping& g, double peak_softness) {
  const bool single = joints.dim() == 3;
  if ((joints.dim() != 3 && joints.dim() != 4) || joints.size(-3) < 2 || joints.size(-1) != 3)
    throw Error(ErrorCode::kInternal, "region_effort", "expected joints [T >= 2, J, 3] or [B, T >= 2, J, 3]");
  auto j = single ? joints.unsqueeze(0) : joints;
  const int64_t J = j.size(2), G = static_cast<int64_t>(g.groups.size());
  // Each region's mean over its joints, as one [J, G] averaging matrix (filled on the host:
  // this runs at every DDIM step).
  std::vector<float> average(static_cast<size_t>(J * G), 0.0f);
  for (int64_t k = 0; k < G; ++k) {
    const auto& members = g.groups[static_cast<size_t>(k)];
    for (int n : members) {
      if (n >= J)
        throw Error("grouping '" + g.name + "' uses joint " + std::to_string(n) + " but the motion has " +
                    std::to_string(J) + " joints");
      average[static_cast<size_t>(n * G + k)] = 1.0f / static_cast<float>(members.size());
    }
  }
  using torch::indexing::Slice;
  auto step = j.index({Slice(), Slice(1, torch::indexing::None)}) - j.index({Slice(), Slice(0, -1)});
  // The small constant keeps the gradient finite where a joint stands still.
  auto displacement = torch::sqrt(step.pow(2).sum(-1) + 1e-12);                                     // [B, T-1, J]
  auto per_region = torch::matmul(displacement, torch::tensor(average, j.options()).view({J, G}));  // [B, T-1, G]
  auto peak = std::get<0>(per_region.max(1));
  if (peak_softness > 0) {
    auto tau = (peak_softness * peak.detach()).clamp_min(1e-6).unsqueeze(1);
    auto soft = tau.squeeze(1) * torch::logsumexp(per_region / tau, 1);
    peak = peak.detach() + (soft - soft.detach());  // the value of the max, the gradient of the soft max
  }
  auto collective = per_region.sum(1);
  if (single) return {peak.squeeze(0), collective.squeeze(0)};
  return {peak, collective};
}

torch::Tensor foot_skate(const torch::Tensor& joints, const std::vector<int>& feet) {
  if (joints.dim() != 4 || joints.size(1) < 2 || joints.size(3) != 3 || feet.empty())
    throw Error(ErrorCode::kInternal, "foot_skate", "expected joints [B, T >= 2, J, 3] and some feet");
  for (int f : feet)
    if (f < 0 || f >= joints.size(2))
      throw Error(ErrorCode::kInternal, "foot_skate",
                  "foot joint " + std::to_string(f) + " outside " + std::to_string(joints.size(2)) + " joints");
  using torch::indexing::Slice;
  auto p = joints.index_select(2, torch::tensor(std::vector<int64_t>(feet.begin(), feet.end()), torch::kLong));
  auto a = p.index({Slice(), Slice(0, -1)}), b = p.index({Slice(), Slice(1, torch::indexing::None)});
  torch::Tensor w;
  {
    torch::NoGradGuard ng;
    // As plausibility's: a foot within kFootContactHeight of the motion's lowest foot counts
    // fully, one twice as high not at all.
    auto floor = std::get<0>(p.select(3, 1).flatten(1).min(1)).view({-1, 1, 1});
    auto h = 0.5 * (a.select(3, 1) + b.select(3, 1)) - floor;
    w = (2 - torch::pow(2.0, h / kFootContactHeight)).clamp(0, 1);
  }
  auto d = b - a;
  // The small constant keeps the gradient finite where a foot stands still.
  auto speed = torch::sqrt(d.select(3, 0).pow(2) + d.select(3, 2).pow(2) + 1e-12);
  return (w * speed).sum({1, 2}) / static_cast<double>((joints.size(1) - 1) * static_cast<int64_t>(feet.size()));
}

}  // namespace effort
