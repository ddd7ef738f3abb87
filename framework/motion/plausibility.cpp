#include "framework/motion/plausibility.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/core/error.h"

namespace effort {

double foot_skate(const Joints& j, const SkeletonDef& sk) {
  std::vector<int> feet = sk.feet_left;
  feet.insert(feet.end(), sk.feet_right.begin(), sk.feet_right.end());
  for (int f : feet)
    if (f < 0 || f >= j.joints) throw Error("foot_skate: foot joint " + std::to_string(f) + " outside a " + std::to_string(j.joints) + "-joint motion");
  if (j.frames < 2 || feet.empty()) return 0;
  double floor = std::numeric_limits<double>::infinity();
  for (int t = 0; t < j.frames; ++t)
    for (int f : feet) floor = std::min(floor, j.at(t, f).y);
  constexpr double kContactHeight = 0.05;
  double sum = 0;
  for (int t = 0; t + 1 < j.frames; ++t)
    for (int f : feet) {
      const Vec3 &a = j.at(t, f), &b = j.at(t + 1, f);
      const double h = 0.5 * (a.y + b.y) - floor;
      const double w = std::clamp(2 - std::pow(2.0, h / kContactHeight), 0.0, 1.0);
      sum += w * std::hypot(b.x - a.x, b.z - a.z);
    }
  return sum / (static_cast<double>(j.frames - 1) * feet.size());
}

double bone_length_excess(const Joints& copy, const Joints& original, const SkeletonDef& sk) {
  if (copy.joints != original.joints || copy.joints != sk.num_joints())
    throw Error("bone_length_excess: motions of " + std::to_string(copy.joints) + " and " + std::to_string(original.joints) +
                " joints for a " + std::to_string(sk.num_joints()) + "-joint skeleton");
  const int n = sk.num_joints();
  std::vector<double> lo(n, std::numeric_limits<double>::infinity()), hi(n, -std::numeric_limits<double>::infinity());
  auto length = [&](const Joints& j, int t, int q) { return norm(j.at(t, q) - j.at(t, sk.parents[q])); };
  for (int t = 0; t < original.frames; ++t)
    for (int q = 0; q < n; ++q)
      if (sk.parents[q] >= 0) lo[q] = std::min(lo[q], length(original, t, q)), hi[q] = std::max(hi[q], length(original, t, q));
  if (original.frames == 0) throw Error("bone_length_excess: the original has no frames");
  double worst = 0;
  for (int t = 0; t < copy.frames; ++t)
    for (int q = 0; q < n; ++q) {
      if (sk.parents[q] < 0) continue;
      const double l = length(copy, t, q);
      // NaN positions must not pass as "within range".
      if (!std::isfinite(l)) return std::numeric_limits<double>::infinity();
      worst = std::max({worst, lo[q] - l, l - hi[q]});
    }
  return worst;
}

}  // namespace effort
