#include "framework/motion/region_warp.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "framework/core/error.h"

namespace effort {

namespace {

bool is_rotation(BvhChannel c) { return c == BvhChannel::kXrot || c == BvhChannel::kYrot || c == BvhChannel::kZrot; }

/// a + f (b - a), for angles in degrees the short way round (mocap exporters wrap at +-180).
double lerp_channel(double a, double b, double f, bool rotation) {
  double d = b - a;
  if (rotation) d = std::remainder(d, 360.0);
  return a + f * d;
}

/// A joint's local rotation from its channel values (`v` points at its first channel), composed
/// in the channels' order as forward kinematics does.
Quat local_rotation(const BvhJoint& jt, const double* v) {
  constexpr double kDeg = 3.14159265358979323846 / 180;
  Quat q;
  for (size_t ch = 0; ch < jt.channels.size(); ++ch) switch (jt.channels[ch]) {
      case BvhChannel::kXrot:
        q = q * axis_angle({1, 0, 0}, v[ch] * kDeg);
        break;
      case BvhChannel::kYrot:
        q = q * axis_angle({0, 1, 0}, v[ch] * kDeg);
        break;
      case BvhChannel::kZrot:
        q = q * axis_angle({0, 0, 1}, v[ch] * kDeg);
        break;
      default:
        break;
    }
  return q;
}

double angle_between(const Quat& a, const Quat& b) {
  const double d = std::fabs(a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z);
  return 2 * std::acos(std::min(1.0, d));
}

}  // namespace

Bvh warp_regions(const Bvh& bvh, const std::vector<int>& owners, const std::vector<double>& speed) {
  if (owners.size() != bvh.joints.size())
    throw Error("warp_regions: " + std::to_string(owners.size()) + " owners for " + std::to_string(bvh.joints.size()) +
                " joints");
  double fastest = 1;
  for (double s : speed) {
    if (!(s >= 0.25 && s <= 4))
      throw Error("warp_regions: a region's speed must be in [0.25, 4], got " + std::to_string(s));
    fastest = std::max(fastest, s);
  }
  Bvh out = bvh;
  if (bvh.frames < 2) return out;
  const int c = bvh.channels_per_frame;
  const int last = bvh.frames - 1;
  out.frames = static_cast<int>(std::floor(last / fastest + 1e-9)) + 1;
  out.values.assign(bvh.values.begin(), bvh.values.begin() + static_cast<long>(out.frames) * c);
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    const int g = owners[j];
    if (g < 0 || g >= static_cast<int>(speed.size()) || speed[g] == 1) continue;
    const BvhJoint& jt = bvh.joints[j];
    const size_t n = jt.channels.size();
    std::vector<double> mid(n);
    for (int t = 0; t < out.frames; ++t) {
      const double src = std::min(t * speed[g], static_cast<double>(last));
      const int a = static_cast<int>(std::floor(src)), b = std::min(a + 1, last);
      const double f = src - a;
      const double* va = &bvh.values[static_cast<size_t>(a) * c + jt.first_channel];
      const double* vb = &bvh.values[static_cast<size_t>(b) * c + jt.first_channel];
      for (size_t ch = 0; ch < n; ++ch) mid[ch] = lerp_channel(va[ch], vb[ch], f, is_rotation(jt.channels[ch]));
      // Channel-wise Euler interpolation is right only while both frames use nearby angle
      // triples; where the exporter switched to an equivalent triple (near gimbal lock) the
      // halfway triple is a different pose, a detour off the short arc from a to b. Such a step
      // takes the nearer frame's channels instead.
      const Quat qa = local_rotation(jt, va), qb = local_rotation(jt, vb), qm = local_rotation(jt, mid.data());
      constexpr double kDetour = 2 * 3.14159265358979323846 / 180;
      if (angle_between(qa, qm) + angle_between(qm, qb) > angle_between(qa, qb) + kDetour) {
        const double* near = f < 0.5 ? va : vb;
        for (size_t ch = 0; ch < n; ++ch)
          if (is_rotation(jt.channels[ch])) mid[ch] = near[ch];
      }
      for (size_t ch = 0; ch < n; ++ch) out.values[static_cast<size_t>(t) * c + jt.first_channel + ch] = mid[ch];
    }
  }
  return out;
}

}  // namespace effort
