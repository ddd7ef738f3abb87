#pragma once
// A joint-position sequence (frames x joints x 3) and its conversion to and from .npy arrays.
#include <string>
#include <vector>

#include "framework/motion/npy.h"
#include "framework/motion/vec.h"

namespace effort {

/// World positions of J joints over T frames, row-major by frame.
struct Joints {
  int frames = 0, joints = 0;
  std::vector<Vec3> p;

  Joints() = default;
  Joints(int t, int j) : frames(t), joints(j), p(static_cast<size_t>(t) * j) {}
  Vec3& at(int t, int j) { return p[static_cast<size_t>(t) * joints + j]; }
  const Vec3& at(int t, int j) const { return p[static_cast<size_t>(t) * joints + j]; }
  /// Frames [begin, end).
  Joints slice(int begin, int end) const;
};

/// Checks a T x J x 3 array (J == `expect_joints` unless 0) of finite values; `what` names the source.
Joints joints_from_array(const NdArray& a, const std::string& what, int expect_joints = 0);
NdArray to_array(const Joints& j);

/// Mean distance (metres) between the positions of `joints` in `a` and `b` over their common
/// frames (0 when there are none): how far an edit moved what it was to leave alone.
double mean_joint_distance(const Joints& a, const Joints& b, const std::vector<int>& joints);

/// The same for the positions relative to joint `root` in each frame: the pose without the
/// path it travels (what a region keeps when what carries it moves).
double mean_local_joint_distance(const Joints& a, const Joints& b, const std::vector<int>& joints, int root = 0);

}  // namespace effort
