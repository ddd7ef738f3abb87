#pragma once
// Maps a BVH skeleton onto a target skeleton (SMPL-22) by a YAML preset: each target joint is a
// BVH joint, or a point between two BVH joints; units are scaled to metres and Z-up turned Y-up.
#include <memory>
#include <string>
#include <vector>

#include "framework/motion/bvh.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// A retarget preset as a plugin (kind "bvh_preset"): its YAML text, built in or from a file.
class RetargetPreset {
 public:
  static constexpr const char* kKind = "bvh_preset";
  virtual ~RetargetPreset() = default;
  virtual const std::string& yaml() const = 0;
  virtual const std::string& source() const = 0;
};

/// A resolved preset: for each target joint, two BVH joints and a blend factor.
struct RetargetMap {
  struct Pick {
    int a = -1, b = -1;
    double t = 0;  // position = lerp(a, b, t)
  };
  std::string name;
  double scale = 1;
  bool z_up = false;
  std::vector<Pick> picks;  // one per target joint

  /// Resolves `yaml` against a BVH file's joints; unknown names fail listing the file's joints.
  static RetargetMap resolve(const std::string& yaml, const std::string& source, const SkeletonDef& target,
                             const Bvh& bvh);
  /// World positions of the target joints (metres, Y up) from BVH world positions.
  Joints apply(const Joints& bvh_world) const;
};

/// The preset's YAML: a registered name ("bandai", "cmu") or a path to a YAML file.
std::string preset_yaml(const std::string& name_or_path, std::string* source = nullptr);
/// BVH file -> target-skeleton world positions at the file's frame rate.
Joints bvh_to_skeleton(const Bvh& bvh, const std::string& preset, const SkeletonDef& target);

}  // namespace effort
