#pragma once
// Skeleton definitions as data (framework/motion/skeletons/*.yaml, or a user's file): joint names,
// parents, HumanML3D's kinematic chain and raw offsets, reference bone lengths and groupings.
#include <map>
#include <string>
#include <vector>

#include "framework/motion/vec.h"

namespace effort {

/// A named partition (or cover) of the joints into regions, e.g. the effort regions of skeletons/smpl22.yaml.
struct Grouping {
  std::string name, doc;
  std::vector<std::string> group_names;
  std::vector<std::vector<int>> groups;
  int index(const std::string& group) const;  // throws with the known names
  /// The joints of the groups marked in `marked` [groups] that no unmarked group also has (an
  /// overlapping grouping shares joints): what stays untouched when the unmarked groups change.
  std::vector<int> joints_only_in(const std::vector<bool>& marked) const;
  /// The groups that ride on group `carrier` in world space: those with a joint below one of the
  /// carrier's joints in the tree `parents` (the pelvis carries every other region, the spine the
  /// arms and head, a leg nothing). Their world-space effort moves when the carrier's does.
  std::vector<bool> riding_on(int carrier, const std::vector<int>& parents) const;
};

/// A skeleton definition loaded from YAML.
struct SkeletonDef {
  std::string name, title;  // title: how messages name it (default: the name)
  std::vector<std::string> joints;
  std::vector<int> parents;
  std::vector<std::vector<int>> chains;
  std::vector<Vec3> raw_offsets;
  std::vector<double> reference_lengths;
  int face[4] = {0, 0, 0, 0};
  std::vector<int> feet_left, feet_right;
  int leg_joints[2] = {0, 0};
  std::map<std::string, Grouping> groupings;
  /// The grouping whose groups are the effort regions (and the latent groups, in order): the
  /// YAML's `effort_grouping`, or its only grouping.
  std::string effort_grouping;
  /// VAE pooling: level-1 nodes as joint sets, level-2 groups as sets of level-1 nodes (may be empty).
  std::vector<std::vector<int>> pool_level1, pool_level2;

  int num_joints() const { return static_cast<int>(joints.size()); }
  int index(const std::string& joint) const;  // throws with the nearest name
  const Grouping& grouping(const std::string& name) const;
  /// The effort regions: grouping(effort_grouping); an Error where the file names none.
  const Grouping& effort_regions() const;
  std::vector<std::string> grouping_names() const;
  /// Reference bone vectors: raw direction times reference length (HumanML3D's tgt_offsets).
  std::vector<Vec3> reference_offsets() const;
  /// The foot joints: feet_left, then feet_right.
  std::vector<int> feet() const;
  /// The effort regions that carry the root over the ground [groups]: those holding a foot
  /// joint. The root travels only as far as they step: an edit of the root moves them too.
  std::vector<bool> ground_carriers() const;

  /// "smpl22" (built in) or a path to a YAML file.
  static const SkeletonDef& builtin(const std::string& name = "smpl22");
  static SkeletonDef load_file(const std::string& path);
  static SkeletonDef parse(const std::string& yaml_text, const std::string& source);
};

}  // namespace effort
