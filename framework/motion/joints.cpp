#include "framework/motion/joints.h"

#include <algorithm>
#include <cmath>

#include "framework/core/error.h"

namespace effort {

Joints Joints::slice(int begin, int end) const {
  Joints out(end - begin, joints);
  for (int t = begin; t < end; ++t)
    for (int j = 0; j < joints; ++j) out.at(t - begin, j) = at(t, j);
  return out;
}

Joints joints_from_array(const NdArray& a, const std::string& what, int expect_joints) {
  if (a.shape.size() != 3 || a.shape[2] != 3)
    throw Error(what + ": expected joint positions of shape (frames, joints, 3), got " + a.shape_str());
  if (expect_joints && a.shape[1] != static_cast<size_t>(expect_joints))
    throw Error(what + ": expected " + std::to_string(expect_joints) + " joints, got shape " + a.shape_str());
  if (a.shape[0] < 2) throw Error(what + ": need at least 2 frames, got " + std::to_string(a.shape[0]));
  a.require_finite(what);
  Joints j(static_cast<int>(a.shape[0]), static_cast<int>(a.shape[1]));
  for (size_t i = 0; i < j.p.size(); ++i) j.p[i] = {a.data[3 * i], a.data[3 * i + 1], a.data[3 * i + 2]};
  return j;
}

NdArray to_array(const Joints& j) {
  NdArray a;
  a.shape = {static_cast<size_t>(j.frames), static_cast<size_t>(j.joints), 3};
  a.data.resize(j.p.size() * 3);
  for (size_t i = 0; i < j.p.size(); ++i) {
    a.data[3 * i] = j.p[i].x;
    a.data[3 * i + 1] = j.p[i].y;
    a.data[3 * i + 2] = j.p[i].z;
  }
  return a;
}

namespace {

double mean_distance(const Joints& a, const Joints& b, const std::vector<int>& joints, int root) {
  double sum = 0;
  long n = 0;
  const int frames = std::min(a.frames, b.frames);
  const bool local = root >= 0 && root < a.joints && root < b.joints;
  for (int j : joints) {
    if (j < 0 || j >= a.joints || j >= b.joints) continue;
    for (int t = 0; t < frames; ++t) {
      Vec3 d = a.at(t, j) - b.at(t, j);
      if (local) d = d - (a.at(t, root) - b.at(t, root));
      sum += std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
      ++n;
    }
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

}  // namespace

double mean_joint_distance(const Joints& a, const Joints& b, const std::vector<int>& joints) {
  return mean_distance(a, b, joints, -1);
}

double mean_local_joint_distance(const Joints& a, const Joints& b, const std::vector<int>& joints, int root) {
  return mean_distance(a, b, joints, root);
}

}  // namespace effort
