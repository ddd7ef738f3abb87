#include "framework/motion/region_warp.h"

#include <cmath>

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

}  // namespace

Bvh warp_regions(const Bvh& bvh, const std::vector<int>& owners, const std::vector<double>& speed) {
  if (owners.size() != bvh.joints.size())
    throw Error("warp_regions: " + std::to_string(owners.size()) + " owners for " + std::to_string(bvh.joints.size()) + " joints");
  double fastest = 1;
  for (double s : speed) {
    if (!(s >= 0.25 && s <= 4)) throw Error("warp_regions: a region's speed must be in [0.25, 4], got " + std::to_string(s));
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
    for (int t = 0; t < out.frames; ++t) {
      const double src = std::min(t * speed[g], static_cast<double>(last));
      const int a = static_cast<int>(std::floor(src)), b = std::min(a + 1, last);
      const double f = src - a;
      for (size_t ch = 0; ch < jt.channels.size(); ++ch) {
        const int col = jt.first_channel + static_cast<int>(ch);
        out.values[static_cast<size_t>(t) * c + col] = lerp_channel(bvh.values[static_cast<size_t>(a) * c + col],
                                                                    bvh.values[static_cast<size_t>(b) * c + col], f,
                                                                    is_rotation(jt.channels[ch]));
      }
    }
  }
  return out;
}

}  // namespace effort
