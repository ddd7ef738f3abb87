#pragma once
// Writes joint positions as a BVH file on the SMPL-22 skeleton: rest offsets from the reference
// bone lengths (centimetres, Y up), per-joint rotations from IK, and position channels on every
// joint (as the Bandai Namco files do) so that importers reproduce the positions exactly.
#include <string>

#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

std::string bvh_from_joints(const Joints& joints, const SkeletonDef& skeleton, double fps = 20);
void write_bvh(const std::string& path, const Joints& joints, const SkeletonDef& skeleton, double fps = 20);

}  // namespace effort
