#pragma once
// The HumanML3D motion representation (Guo et al. 2022), reimplemented from the official
// pipeline: uniform skeleton, floor, origin, face +Z, IK to 6D rotations, root-relative
// positions, velocities and foot contacts -> 263 features for N-1 frames; and recover_from_ric.
#include "framework/motion/joints.h"
#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"

namespace effort::hml {

constexpr int kFeatureDim = 263;

/// Feature layout for J joints: [0] root y angular velocity, [1:3] root xz velocity, [3] root
/// height, ric (J-1)*3, rot6d (J-1)*6, local velocity J*3, 4 foot contacts.
struct Layout {
  int joints;
  int ric() const { return 4; }
  int rot() const { return 4 + (joints - 1) * 3; }
  int vel() const { return rot() + (joints - 1) * 6; }
  int feet() const { return vel() + joints * 3; }
  int dim() const { return feet() + 4; }
};

struct FeatureOptions {
  /// Retarget onto the skeleton's reference bone lengths; false uses the clip's own (frame 0).
  bool retarget = true;
  double feet_threshold = 0.002;
};

/// Rescales a clip to the target bone vectors by IK (unsmoothed) and FK (HumanML3D's
/// uniform_skeleton); the root trajectory scales with the leg-length ratio.
Joints uniform_skeleton(const Joints& positions, const SkeletonDef& sk, const std::vector<Vec3>& target_offsets);

/// Per-frame, per-joint local rotations (HumanML3D's inverse_kinematics_np).
std::vector<Quat> inverse_kinematics(const Joints& positions, const SkeletonDef& sk, bool smooth_forward);
/// Joint positions from local rotations, root positions and bone vectors.
Joints forward_kinematics(const std::vector<Quat>& quats, const std::vector<Vec3>& root, const SkeletonDef& sk,
                          const std::vector<Vec3>& offsets);

/// Result of feature extraction: N-1 feature rows and the canonical global positions (N frames).
struct Features {
  NdArray features;  // (N-1, 263)
  Joints global;     // canonicalised positions: floor at 0, first root xz at origin, facing +Z
};
Features extract_features(const Joints& positions, const SkeletonDef& sk, const FeatureOptions& opt = {});

/// Joint positions (T, J, 3) from features (T, dim).
Joints recover_from_ric(const NdArray& features, int joints = 22);

/// Gaussian smoothing along time with scipy.ndimage.gaussian_filter1d semantics (mode nearest,
/// truncate 4).
std::vector<Vec3> gaussian_filter(const std::vector<Vec3>& x, double sigma);

/// Checks a (T, 263) finite feature array; `what` names its source.
void check_features(const NdArray& a, const std::string& what, int joints = 22);

}  // namespace effort::hml
