#include "framework/motion/bvh_export.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/npy.h"

namespace effort {

namespace {

constexpr double kCm = 100.0;

// Euler angles (degrees) for channel order Z X Y: R = Rz(a) Rx(b) Ry(c).
void euler_zxy(const Quat& q, double& z, double& x, double& y) {
  Mat3 m = to_matrix(q);
  double sb = std::max(-1.0, std::min(1.0, m.m[2][1]));
  x = std::asin(sb);
  z = std::atan2(-m.m[0][1], m.m[1][1]);
  y = std::atan2(-m.m[2][0], m.m[2][2]);
  z *= 180.0 / M_PI;
  x *= 180.0 / M_PI;
  y *= 180.0 / M_PI;
}

// World rotation of each joint per frame: the pelvis takes the root (facing) rotation, every other
// joint the IK rotation of the bone to its first child in a kinematic chain; leaves keep their
// parent's.
std::vector<Quat> world_rotations(const Joints& j, const SkeletonDef& sk) {
  const int J = sk.num_joints();
  std::vector<Quat> q = hml::inverse_kinematics(j, sk, false);
  std::vector<Quat> w(static_cast<size_t>(j.frames) * J);
  for (int t = 0; t < j.frames; ++t) {
    const Quat* qt = q.data() + static_cast<size_t>(t) * J;
    Quat* wt = w.data() + static_cast<size_t>(t) * J;
    std::vector<bool> set(J, false);
    wt[0] = qt[0];
    set[0] = true;
    for (const auto& chain : sk.chains) {
      Quat r = qt[0];
      for (size_t i = 1; i < chain.size(); ++i) {
        r = r * qt[chain[i]];
        int owner = chain[i - 1];
        if (!set[owner]) {
          wt[owner] = r;
          set[owner] = true;
        }
      }
    }
    for (int k = 1; k < J; ++k)
      if (!set[k]) wt[k] = wt[sk.parents[k]];
  }
  return w;
}

}  // namespace

std::string bvh_from_joints(const Joints& jt, const SkeletonDef& sk, double fps) {
  const int J = sk.num_joints();
  if (jt.joints != J)
    throw Error("BVH export: expected " + std::to_string(J) + " joints, got " + std::to_string(jt.joints));
  if (jt.frames < 1) throw Error("BVH export: no frames");
  for (const auto& p : jt.p)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error("BVH export: positions must be finite");
  std::vector<Vec3> rest = sk.reference_offsets();
  std::vector<std::vector<int>> children(J);
  for (int k = 1; k < J; ++k) children[sk.parents[k]].push_back(k);
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(6);
  os << "HIERARCHY\n";
  std::function<void(int, int)> emit = [&](int k, int depth) {
    std::string pad(depth * 2, ' ');
    os << pad << (k == 0 ? "ROOT " : "JOINT ") << sk.joints[k] << "\n" << pad << "{\n";
    Vec3 o = k == 0 ? Vec3{} : rest[k] * kCm;
    os << pad << "  OFFSET " << o.x << " " << o.y << " " << o.z << "\n";
    os << pad << "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
    for (int c : children[k]) emit(c, depth + 1);
    if (children[k].empty()) {
      Vec3 e = normalized(sk.raw_offsets[k]) * 5.0;
      os << pad << "  End Site\n"
         << pad << "  {\n"
         << pad << "    OFFSET " << e.x << " " << e.y << " " << e.z << "\n"
         << pad << "  }\n";
    }
    os << pad << "}\n";
  };
  emit(0, 0);
  std::vector<Quat> w = world_rotations(jt, sk);
  os << "MOTION\nFrames: " << jt.frames << "\nFrame Time: " << 1.0 / fps << "\n";
  // Channel values in hierarchy (depth-first) order.
  std::vector<int> order;
  std::function<void(int)> walk = [&](int k) {
    order.push_back(k);
    for (int c : children[k]) walk(c);
  };
  walk(0);
  for (int t = 0; t < jt.frames; ++t) {
    const Quat* wt = w.data() + static_cast<size_t>(t) * J;
    bool first = true;
    for (int k : order) {
      Vec3 pos;
      Quat local;
      if (k == 0) {
        pos = jt.at(t, 0) * kCm;
        local = wt[0];
      } else {
        int p = sk.parents[k];
        pos = rotate(inverse(wt[p]), jt.at(t, k) - jt.at(t, p)) * kCm;
        local = inverse(wt[p]) * wt[k];
      }
      double z, x, y;
      euler_zxy(local, z, x, y);
      os << (first ? "" : " ") << pos.x << " " << pos.y << " " << pos.z << " " << z << " " << x << " " << y;
      first = false;
    }
    os << "\n";
  }
  return os.str();
}

void write_bvh(const std::string& path, const Joints& joints, const SkeletonDef& skeleton, double fps) {
  write_file_atomic(path, bvh_from_joints(joints, skeleton, fps));
}

}  // namespace effort
