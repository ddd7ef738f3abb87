#pragma once
// Physical plausibility of joint motion, for checking synthetic copies of real clips against the
// clip they came from: feet that slide while on the floor, and bones that change length.
#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// Foot skating (as in GMD, Karunratanakul et al. 2023): per frame and foot joint, the horizontal
/// displacement times a contact weight 2 - 2^(h / 5 cm) clamped to [0, 1], h the joint's height
/// above the clip's lowest foot joint; the mean over frames and foot joints, in metres per frame.
/// Positions in metres, Y up.
double foot_skate(const Joints& j, const SkeletonDef& sk);

/// How far any bone (joint to parent) of `copy` gets outside the range of lengths that bone spans
/// in `original`, at worst, in the positions' units (0 when every bone stays within its range).
double bone_length_excess(const Joints& copy, const Joints& original, const SkeletonDef& sk);

}  // namespace effort
