#pragma once
// The built-in skeleton's rest pose standing on the floor: the synthetic motion that the tests of
// hand-made descriptors and of the calibration ladder build their cases on.
#include <algorithm>
#include <vector>

#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort::test {

/// The reference skeleton at rest, its lowest foot joint at y = 0, held for `frames` frames.
inline Joints rest_pose(int frames) {
  const SkeletonDef& sk = SkeletonDef::builtin();
  const auto offsets = sk.reference_offsets();
  std::vector<Vec3> pose(static_cast<size_t>(sk.num_joints()));
  for (int q = 1; q < sk.num_joints(); ++q) pose[q] = pose[sk.parents[q]] + offsets[q];
  double low = 1e9;
  for (int f : sk.feet()) low = std::min(low, pose[f].y);
  Joints j(frames, sk.num_joints());
  for (int t = 0; t < frames; ++t)
    for (int q = 0; q < sk.num_joints(); ++q) j.at(t, q) = pose[q] + Vec3{0, -low, 0};
  return j;
}

}  // namespace effort::test
