#pragma once
// A motion a user brings (issue 25: edit and transfer): a HumanML3D features file (T x 263), a
// joints file (T x 22 x 3, 20 fps) or a BVH file, read into the features the run's VAE takes by
// the same FK, retargeting and feature pipeline as `effort data prepare`.
#include <optional>
#include <string>

#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"

namespace effort {

struct MotionFile {
  NdArray features;  // (T, 263), unnormalised, 20 fps
  std::string kind;  // "features", "joints" or "bvh"
  /// The clip's first caption where the file sits in a HumanML3D-layout folder
  /// (ROOT/new_joint_vecs/ID.npy beside ROOT/texts/ID.txt).
  std::optional<std::string> caption;
};

/// The most joint positions (frames x joints) a bounded read (`max_frames` > 0) makes from a BVH:
/// 4 million, 96 MB as doubles (a minute at 120 fps of a 500-joint rig).
inline constexpr long kMaxBvhPositions = 4000000;

/// Reads `path` (.npy or .bvh; `preset` names the BVH retargeting, as in `data prepare`). Errors
/// name the file and what was expected.
/// The same from a file's bytes (`format` "npy" or "bvh"; `name` for messages): what a client
/// uploads to the service. `max_frames` > 0 bounds its length at 20 fps, checked before any
/// resampling or feature extraction (a BVH of long frame times resamples to many more frames).
MotionFile parse_motion_file(const std::string& bytes, const std::string& name, const std::string& format,
                             const SkeletonDef& skeleton, const std::string& preset = "bandai", int max_frames = 0);
MotionFile read_motion_file(const std::string& path, const SkeletonDef& skeleton, const std::string& preset = "bandai");

}  // namespace effort
