#include "framework/motion/plausibility.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/motion/motion_features.h"

namespace effort {

double foot_skate(const Joints& j, const SkeletonDef& sk) {
  const std::vector<int> feet = sk.feet();
  for (int f : feet)
    if (f < 0 || f >= j.joints)
      throw Error("foot_skate: foot joint " + std::to_string(f) + " outside a " + std::to_string(j.joints) +
                  "-joint motion");
  if (j.frames < 2 || feet.empty()) return 0;
  double floor = std::numeric_limits<double>::infinity();
  for (int t = 0; t < j.frames; ++t)
    for (int f : feet) floor = std::min(floor, j.at(t, f).y);
  double sum = 0;
  for (int t = 0; t + 1 < j.frames; ++t)
    for (int f : feet) {
      const Vec3 &a = j.at(t, f), &b = j.at(t + 1, f);
      const double h = 0.5 * (a.y + b.y) - floor;
      const double w = std::clamp(2 - std::pow(2.0, h / kFootContactHeight), 0.0, 1.0);
      sum += w * std::hypot(b.x - a.x, b.z - a.z);
    }
  return sum / (static_cast<double>(j.frames - 1) * feet.size());
}

double bone_length_excess(const Joints& copy, const Joints& original, const SkeletonDef& sk) {
  if (copy.joints != original.joints || copy.joints != sk.num_joints())
    throw Error("bone_length_excess: motions of " + std::to_string(copy.joints) + " and " +
                std::to_string(original.joints) + " joints for a " + std::to_string(sk.num_joints()) +
                "-joint skeleton");
  const int n = sk.num_joints();
  std::vector<double> lo(n, std::numeric_limits<double>::infinity()), hi(n, -std::numeric_limits<double>::infinity());
  auto length = [&](const Joints& j, int t, int q) { return norm(j.at(t, q) - j.at(t, sk.parents[q])); };
  for (int t = 0; t < original.frames; ++t)
    for (int q = 0; q < n; ++q)
      if (sk.parents[q] >= 0)
        lo[q] = std::min(lo[q], length(original, t, q)), hi[q] = std::max(hi[q], length(original, t, q));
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

Plausibility measure_plausibility(const Joints& j, const SkeletonDef& sk, double fps) {
  if (j.joints != sk.num_joints())
    throw Error("plausibility: a " + std::to_string(j.joints) + "-joint motion for a " +
                std::to_string(sk.num_joints()) + "-joint skeleton");
  Plausibility p;
  p.foot_skate = foot_skate(j, sk);
  const std::vector<int> feet = sk.feet();
  if (j.frames > 0 && !feet.empty()) {
    for (int t = 0; t < j.frames; ++t) {
      double low = std::numeric_limits<double>::infinity();
      for (int f : feet) low = std::min(low, j.at(t, f).y);
      p.penetration += std::max(0.0, -low);
      p.floating += std::max(0.0, low - kFootContactHeight);
    }
    p.penetration /= j.frames;
    p.floating /= j.frames;
  }
  if (j.frames >= 4) {
    double s = 0;
    for (int t = 0; t + 3 < j.frames; ++t)
      for (int q = 0; q < j.joints; ++q) {
        const Vec3 d = j.at(t + 3, q) - j.at(t + 2, q) * 3.0 + j.at(t + 1, q) * 3.0 - j.at(t, q);
        s += norm(d);
      }
    p.jerk = s / (static_cast<double>(j.frames - 3) * j.joints) * fps * fps * fps;
  }
  if (j.frames >= 2) {
    double s = 0;
    int bones = 0;
    for (int q = 0; q < j.joints; ++q) {
      if (sk.parents[q] < 0) continue;
      std::vector<double> len(static_cast<size_t>(j.frames));
      double mean = 0;
      for (int t = 0; t < j.frames; ++t) mean += len[t] = norm(j.at(t, q) - j.at(t, sk.parents[q]));
      mean /= j.frames;
      double var = 0;
      for (double l : len) var += (l - mean) * (l - mean);
      s += std::sqrt(var / j.frames);
      ++bones;
    }
    p.bone_deviation = bones ? s / bones : 0;
  }
  p.pfc = physical_foot_contact(j, sk, fps);
  return p;
}

Json Plausibility::to_json() const {
  return {{"foot_skate", json_number(foot_skate)},
          {"penetration", json_number(penetration)},
          {"floating", json_number(floating)},
          {"jerk", json_number(jerk)},
          {"bone_deviation", json_number(bone_deviation)},
          {"pfc", json_number(pfc)}};
}

Plausibility mean_plausibility(const std::vector<Plausibility>& all) {
  Plausibility m;
  for (const auto& p : all) {
    m.foot_skate += p.foot_skate;
    m.penetration += p.penetration;
    m.floating += p.floating;
    m.jerk += p.jerk;
    m.bone_deviation += p.bone_deviation;
    m.pfc += p.pfc;
  }
  if (!all.empty()) {
    const double n = static_cast<double>(all.size());
    m.foot_skate /= n, m.penetration /= n, m.floating /= n, m.jerk /= n, m.bone_deviation /= n, m.pfc /= n;
  }
  return m;
}

}  // namespace effort
