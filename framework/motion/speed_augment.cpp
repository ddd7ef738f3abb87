#include "framework/motion/speed_augment.h"

#include <cmath>

#include "framework/core/error.h"

namespace effort {

Joints speed_up(const Joints& j, int k) {
  if (k < 1 || k > 16) throw Error("speed_up: k must be in [1, 16], got " + std::to_string(k));
  int n = (j.frames + k) / (k + 1);
  Joints out(n, j.joints);
  for (int t = 0; t < n; ++t)
    for (int q = 0; q < j.joints; ++q) out.at(t, q) = j.at(t * (k + 1), q);
  return out;
}

Joints slow_down(const Joints& j, int m) {
  if (m < 1 || m > 16) throw Error("slow_down: m must be in [1, 16], got " + std::to_string(m));
  if (j.frames < 1) return j;
  int n = (j.frames - 1) * (m + 1) + 1;
  Joints out(n, j.joints);
  for (int t = 0; t < n; ++t) {
    int a = t / (m + 1);
    double f = static_cast<double>(t % (m + 1)) / (m + 1);
    int b = std::min(a + 1, j.frames - 1);
    for (int q = 0; q < j.joints; ++q) out.at(t, q) = lerp(j.at(a, q), j.at(b, q), f);
  }
  return out;
}

Joints resample(const Joints& j, double from_fps, double to_fps) {
  if (!(from_fps > 0) || !(to_fps > 0)) throw Error("resample: frame rates must be positive");
  if (std::fabs(from_fps - to_fps) < 1e-9) return j;
  double duration = (j.frames - 1) / from_fps;
  int n = static_cast<int>(std::floor(duration * to_fps + 1e-9)) + 1;
  Joints out(n, j.joints);
  for (int t = 0; t < n; ++t) {
    double src = t * from_fps / to_fps;
    int a = std::min(static_cast<int>(std::floor(src)), j.frames - 1);
    int b = std::min(a + 1, j.frames - 1);
    double f = src - a;
    for (int q = 0; q < j.joints; ++q) out.at(t, q) = lerp(j.at(a, q), j.at(b, q), f);
  }
  return out;
}

}  // namespace effort
