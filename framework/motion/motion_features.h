#pragma once
// Hand-made motion descriptors that no learned evaluator can be blind to, as the dance-generation
// benchmarks compute them (AIST++, Li et al. 2021; Bailando, Siyao et al. 2022) and EDGE's
// physical foot contact score (Tseng et al. 2023). FID_k and FID_g are Frechet distances of the
// kinetic and geometric descriptors of two sets of motions (framework/eval/frechet.h). Positions
// in metres, Y up, torch-free.
#include <vector>

#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// Kinetic descriptor: per joint, the mean over frames of its squared horizontal speed, of its
/// squared vertical speed, and of its acceleration magnitude (each velocity and acceleration the
/// mean of the finite differences within +-2 frames, as fairmotion's KineticFeatures), in m/s
/// and m/s^2 at `fps`. 3 x joints values; all zero for a motion of fewer than 3 frames.
std::vector<float> kinetic_features(const Joints& j, double fps = 20);

/// Number of geometric relations in geometric_features().
inline constexpr int kGeometricRelations = 32;

/// Geometric descriptor: Mueller et al.'s (2005) boolean relations between body parts (a hand in
/// front of the body plane, a foot raised, an elbow bent, a hand moving fast, ...), the 32 that
/// AIST++ evaluates, each averaged over the frames 1 .. T-1: the share of frames where it holds.
/// Thresholds scale with SMPL's rest-pose humerus length, shoulder and hip width, as AIST++'s.
/// Two departures from AIST++'s code: velocities are taken at the motion's `fps` (AIST++ divides
/// by 1/120 s whatever the frame rate), so its velocity thresholds mean what they say; and the
/// kinetic descriptor's acceleration is the plain second difference (fairmotion's has an operator
/// precedence slip). Values are therefore not comparable with published FID_k / FID_g. Empty for
/// a skeleton that does not name SMPL's joints (smpl22 does); an Error for a motion that does not
/// fit the skeleton.
std::vector<float> geometric_features(const Joints& j, const SkeletonDef& sk, double fps = 20);

/// EDGE's physical foot contact score of one motion: the mean over frames of (the slower of the
/// left foot's joints' horizontal displacement) x (the same of the right foot) x (the root's
/// acceleration, its upward part clamped at 0, over the clip's largest): high where both feet
/// slide while the body accelerates with nothing to push on. Times 10,000, as EDGE reports it.
/// The displacements are per frame at the motion's rate (20 fps here, EDGE's 30): values are not
/// on EDGE's scale. 0 for a clip whose root never accelerates.
double physical_foot_contact(const Joints& j, const SkeletonDef& sk, double fps = 20);

}  // namespace effort
