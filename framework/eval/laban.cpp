#include "framework/eval/laban.h"

#include <algorithm>
#include <cmath>

#include "framework/core/error.h"

namespace effort {

LabanEffort laban_effort(const Joints& j, double fps) {
  if (j.frames < 4)
    throw Error(ErrorCode::kInvalidArgument, "laban",
                "a motion of at least 4 frames is needed for jerk, got " + std::to_string(j.frames));
  if (!(fps > 0)) throw Error(ErrorCode::kInvalidArgument, "laban", "fps must be positive");
  // Successive differences: order 1 (velocity) to 3 (jerk), each frame's vectors per joint.
  std::vector<Vec3> d(j.p);
  int frames = j.frames;
  LabanEffort out;
  for (int order = 1; order <= 3; ++order) {
    std::vector<Vec3> next(static_cast<size_t>(frames - 1) * static_cast<size_t>(j.joints));
    for (int t = 0; t + 1 < frames; ++t)
      for (int k = 0; k < j.joints; ++k) {
        const Vec3& a = d[static_cast<size_t>(t) * j.joints + k];
        const Vec3& b = d[static_cast<size_t>(t + 1) * j.joints + k];
        next[static_cast<size_t>(t) * j.joints + k] = {(b.x - a.x) * fps, (b.y - a.y) * fps, (b.z - a.z) * fps};
      }
    d.swap(next);
    --frames;
    double peak = 0;
    for (int t = 0; t < frames; ++t) {
      double sum = 0;
      for (int k = 0; k < j.joints; ++k) {
        const Vec3& v = d[static_cast<size_t>(t) * j.joints + k];
        const double sq = v.x * v.x + v.y * v.y + v.z * v.z;
        sum += order == 1 ? sq : std::sqrt(sq);
      }
      peak = std::max(peak, sum);
    }
    (order == 1 ? out.weight : order == 2 ? out.time : out.flow) = peak;
  }
  return out;
}

}  // namespace effort
