#pragma once
// Physical plausibility of joint motion: feet that slide while on the floor, feet below or above
// it, jerk and bones that change length. For checking synthetic copies of real clips against the
// clip they came from, and for standing beside every control number of a generated motion.
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// Foot skating (as in GMD, Karunratanakul et al. 2023): per frame and foot joint, the horizontal
/// displacement times a contact weight 2 - 2^(h / 5 cm) clamped to [0, 1], h the joint's height
/// above the clip's lowest foot joint; the mean over frames and foot joints, in metres per frame.
/// Positions in metres, Y up.
double foot_skate(const Joints& j, const SkeletonDef& sk);
/// How high above the motion's lowest foot a foot still counts as on the ground (m): fully at
/// this height, not at all at twice it (foot_skate's contact weight); floating is height past it.
inline constexpr double kFootContactHeight = 0.05;

/// How far any bone (joint to parent) of `copy` gets outside the range of lengths that bone spans
/// in `original`, at worst, in the positions' units (0 when every bone stays within its range).
double bone_length_excess(const Joints& copy, const Joints& original, const SkeletonDef& sk);

/// The plausibility measures of one motion (metres, Y up, the floor at y = 0 as HumanML3D puts it).
struct Plausibility {
  double foot_skate = 0;      // foot_skate() above, m/frame
  double penetration = 0;     // mean over frames of how far the lowest foot joint is below the floor, m
  double floating = 0;        // mean over frames of how far the lowest foot joint is more than 5 cm above it, m
  double jerk = 0;            // mean over frames and joints of |third difference of position| * fps^3, m/s^3
  double bone_deviation = 0;  // mean over bones of the standard deviation of its length over frames, m
  double pfc = 0;             // EDGE's physical foot contact score (motion_features.h), x 10^4
  /// {"foot_skate":..,"penetration":..,"floating":..,"jerk":..,"bone_deviation":..,"pfc":..}
  Json to_json() const;
};

/// Measures `j`, sampled at `fps`; an Error names a motion whose joints do not fit the skeleton.
Plausibility measure_plausibility(const Joints& j, const SkeletonDef& sk, double fps = 20);

/// The mean of each measure over motions (all zero for none).
Plausibility mean_plausibility(const std::vector<Plausibility>& all);

}  // namespace effort
