#include "framework/motion/motion_features.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "framework/core/error.h"

namespace effort {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// The mean of the frame-to-frame displacements of joint q over the steps t + k - 1 -> t + k,
/// k = -2 .. 2, that lie inside the clip (fairmotion's sliding window of 2), per frame.
Vec3 window_velocity(const Joints& j, int t, int q) {
  Vec3 sum;
  int n = 0;
  for (int k = -2; k <= 2; ++k) {
    const int b = t + k;
    if (b - 1 < 0 || b >= j.frames) continue;
    sum += j.at(b, q) - j.at(b - 1, q);
    ++n;
  }
  return n ? sum * (1.0 / n) : Vec3{};
}

/// The same for the second differences centred on t + k.
Vec3 window_acceleration(const Joints& j, int t, int q) {
  Vec3 sum;
  int n = 0;
  for (int k = -2; k <= 2; ++k) {
    const int c = t + k;
    if (c - 1 < 0 || c + 1 >= j.frames) continue;
    sum += j.at(c + 1, q) - j.at(c, q) * 2.0 + j.at(c - 1, q);
    ++n;
  }
  return n ? sum * (1.0 / n) : Vec3{};
}

}  // namespace

std::vector<float> kinetic_features(const Joints& j, double fps) {
  std::vector<float> out(static_cast<size_t>(3 * j.joints), 0.0f);
  if (j.frames < 3) return out;
  for (int q = 0; q < j.joints; ++q) {
    double horizontal = 0, vertical = 0, expenditure = 0;
    for (int t = 1; t < j.frames; ++t) {
      const Vec3 v = window_velocity(j, t, q) * fps;
      horizontal += v.x * v.x + v.z * v.z;
      vertical += v.y * v.y;
      expenditure += norm(window_acceleration(j, t, q)) * fps * fps;
    }
    const double n = j.frames - 1.0;
    out[static_cast<size_t>(3 * q)] = static_cast<float>(horizontal / n);
    out[static_cast<size_t>(3 * q + 1)] = static_cast<float>(vertical / n);
    out[static_cast<size_t>(3 * q + 2)] = static_cast<float>(expenditure / n);
  }
  return out;
}

namespace {

// Named points of a relation: a joint, or one of the reference points below.
enum Point : int { kZero = -1, kUp = -2, kDown = -3, kLowest = -4 };

/// One frame of a motion and the one before it, with the relations' reference points.
class Frame {
 public:
  Frame(const Joints& j, int t) : j_(j), t_(t) {
    lowest_ = j.at(t, 0).y;
    for (int q = 1; q < j.joints; ++q) lowest_ = std::min(lowest_, j.at(t, q).y);
  }
  Vec3 at(int p) const { return point(p, t_); }
  Vec3 before(int p) const { return point(p, t_ - 1); }

 private:
  Vec3 point(int p, int t) const {
    switch (p) {
      case kZero:
        return {0, 0, 0};
      case kUp:
        return {0, 1, 0};
      case kDown:
        return {0, -1, 0};
      case kLowest:
        return {0, lowest_, 0};
      default:
        return j_.at(t, p);
    }
  }
  const Joints& j_;
  int t_;
  double lowest_ = 0;
};

/// Signed distance of `p` from the plane through `a` with normal `n` (false for a degenerate plane).
bool beyond(const Vec3& n, const Vec3& a, const Vec3& p, double threshold) {
  const double len = norm(n);
  return len > 1e-12 && dot(p - a, n) / len > threshold;
}

/// The speed of `p` relative to `j1` along `direction` (per second) above the threshold.
bool moving_along(const Frame& f, int j1, int p, const Vec3& direction, double threshold, double fps) {
  const Vec3 v = (f.at(p) - f.at(j1)) - (f.before(p) - f.before(j1));
  const double len = norm(direction);
  return len > 1e-12 && dot(v, direction) / len * fps > threshold;
}

}  // namespace

std::vector<float> geometric_features(const Joints& j, const SkeletonDef& sk, double fps) {
  if (j.joints != sk.num_joints())
    throw Error("geometric features: a " + std::to_string(j.joints) + "-joint motion for a " +
                std::to_string(sk.num_joints()) + "-joint skeleton");
  // The relations are defined on SMPL's joints: a skeleton without them has no descriptor.
  bool named = true;
  auto idx = [&](const char* name) {
    for (int q = 0; q < sk.num_joints(); ++q)
      if (sk.joints[static_cast<size_t>(q)] == name) return q;
    named = false;
    return 0;
  };
  const int root = idx("pelvis"), lhip = idx("l_hip"), rhip = idx("r_hip"), belly = idx("spine1"),
            lknee = idx("l_knee"), rknee = idx("r_knee"), lankle = idx("l_ankle"), rankle = idx("r_ankle"),
            chest = idx("spine3"), ltoes = idx("l_foot"), neck = idx("neck"), lshoulder = idx("l_shoulder"),
            rshoulder = idx("r_shoulder"), lelbow = idx("l_elbow"), relbow = idx("r_elbow"), lwrist = idx("l_wrist"),
            rwrist = idx("r_wrist"), rtoes = idx("r_foot");
  if (!named) return {};
  // SMPL's rest-pose humerus length, shoulder width and hip width, as AIST++ takes them (its
  // joints (0.1991, 0.2368, -0.0181) and (0.4544, 0.2212, -0.0410) for the left shoulder and
  // elbow, ...): every threshold is a multiple of one of these.
  constexpr double hl = 0.25685, sw = 0.39085, hw = 0.11925;

  std::vector<double> sum(kGeometricRelations, 0.0);
  for (int t = 1; t < j.frames; ++t) {
    const Frame f(j, t);
    // Mueller's relations: a point moves relative to j1 along the normal of the plane (j1, j2, j3)
    // or along j1 -> j2; lies beyond a plane; two segments' angle in a range; moves fast. As AIST++
    // computes them, `move` follows its third joint (so its 5th and 6th relations are the same).
    auto nmove = [&](int j1, int j2, int j3, int p, double thr) {
      return moving_along(f, j1, p, cross(f.at(j3) - f.at(j1), f.at(j2) - f.at(j1)), thr, fps);
    };
    auto move = [&](int j1, int j2, int p, double thr) {
      return moving_along(f, j1, p, f.at(j2) - f.at(j1), thr, fps);
    };
    auto plane = [&](int a, int b, int c, int p, double thr) {
      return beyond(cross(f.at(c) - f.at(a), f.at(b) - f.at(a)), f.at(a), f.at(p), thr);
    };
    auto nplane = [&](int n1, int n2, int a, int p, double thr) {
      return beyond(f.at(n2) - f.at(n1), f.at(a), f.at(p), thr);
    };
    auto angle = [&](int a1, int a2, int b1, int b2, double lo, double hi) {
      const Vec3 u = f.at(a2) - f.at(a1), w = f.at(b2) - f.at(b1);
      const double len = norm(u) * norm(w);
      if (len < 1e-12) return false;
      const double deg = std::acos(std::clamp(dot(u, w) / len, -1.0, 1.0)) * 180.0 / kPi;
      return deg > lo && deg < hi;
    };
    auto fast = [&](int p, double thr) { return norm(f.at(p) - f.before(p)) * fps > thr; };
    const std::array<bool, kGeometricRelations> r = {
        nmove(neck, rhip, lhip, rwrist, 1.8 * hl),
        nmove(neck, lhip, rhip, lwrist, 1.8 * hl),
        nplane(chest, neck, neck, rwrist, 0.2 * hl),
        nplane(chest, neck, neck, lwrist, 0.2 * hl),
        move(belly, chest, chest, 1.8 * hl),
        move(belly, chest, chest, 1.8 * hl),
        angle(relbow, rshoulder, relbow, rwrist, 0, 110),
        angle(lelbow, lshoulder, lelbow, lwrist, 0, 110),
        nplane(lshoulder, rshoulder, lwrist, rwrist, 2.5 * sw),
        move(lwrist, rwrist, rwrist, 1.4 * hl),
        move(rwrist, root, lwrist, 1.4 * hl),
        move(lwrist, root, rwrist, 1.4 * hl),
        fast(rwrist, 2.5 * hl),
        fast(lwrist, 2.5 * hl),
        plane(root, lhip, ltoes, rankle, 0.38 * hl),
        plane(root, rhip, rtoes, lankle, 0.38 * hl),
        nplane(kZero, kUp, kLowest, rankle, 1.2 * hl),
        nplane(kZero, kUp, kLowest, lankle, 1.2 * hl),
        nplane(lhip, rhip, lankle, rankle, 2.1 * hw),
        angle(rknee, rhip, rknee, rankle, 0, 110),
        angle(lknee, lhip, lknee, lankle, 0, 110),
        fast(rankle, 2.5 * hl),
        fast(lankle, 2.5 * hl),
        angle(neck, root, rshoulder, relbow, 25, 180),
        angle(neck, root, lshoulder, lelbow, 25, 180),
        angle(neck, root, rhip, rknee, 50, 180),
        angle(neck, root, lhip, lknee, 50, 180),
        plane(rankle, neck, lankle, root, 0.5 * hl),
        angle(neck, root, kZero, kUp, 70, 110),
        nplane(kZero, kDown, kLowest, rwrist, -1.2 * hl),
        nplane(kZero, kDown, kLowest, lwrist, -1.2 * hl),
        fast(root, 2.3 * hl),
    };
    for (int k = 0; k < kGeometricRelations; ++k) sum[static_cast<size_t>(k)] += r[static_cast<size_t>(k)];
  }
  std::vector<float> out(kGeometricRelations, 0.0f);
  if (j.frames >= 2)
    for (int k = 0; k < kGeometricRelations; ++k)
      out[static_cast<size_t>(k)] = static_cast<float>(sum[static_cast<size_t>(k)] / (j.frames - 1));
  return out;
}

double physical_foot_contact(const Joints& j, const SkeletonDef& sk, double fps) {
  if (j.joints != sk.num_joints())
    throw Error("physical foot contact: a " + std::to_string(j.joints) + "-joint motion for a " +
                std::to_string(sk.num_joints()) + "-joint skeleton");
  if (sk.feet_left.empty() || sk.feet_right.empty() || j.frames < 3) return 0;
  const int n = j.frames - 2;
  std::vector<double> accel(static_cast<size_t>(n));
  double largest = 0;
  for (int t = 0; t < n; ++t) {
    Vec3 a = (j.at(t + 2, 0) - j.at(t + 1, 0) * 2.0 + j.at(t, 0)) * (fps * fps);
    a.y = std::max(a.y, 0.0);
    accel[static_cast<size_t>(t)] = norm(a);
    largest = std::max(largest, accel[static_cast<size_t>(t)]);
  }
  if (!(largest > 0)) return 0;
  auto slowest = [&](const std::vector<int>& foot, int t) {
    double v = 1e300;
    for (int q : foot) {
      const Vec3 d = j.at(t + 2, q) - j.at(t + 1, q);
      v = std::min(v, std::hypot(d.x, d.z));
    }
    return v;
  };
  double sum = 0;
  for (int t = 0; t < n; ++t)
    sum += slowest(sk.feet_left, t) * slowest(sk.feet_right, t) * accel[static_cast<size_t>(t)] / largest;
  return sum / n * 10000.0;
}

}  // namespace effort
