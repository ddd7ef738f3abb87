#pragma once
// BVH motion capture files: hierarchy with any channel order, position channels, end sites, and
// forward kinematics to world positions in the file's units.
#include <string>
#include <vector>

#include "framework/motion/joints.h"

namespace effort {

enum class BvhChannel { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

/// One joint (or end site) of a BVH hierarchy.
struct BvhJoint {
  std::string name;  // end sites are named "<parent>_End"
  int parent = -1;
  Vec3 offset;
  std::vector<BvhChannel> channels;
  int first_channel = 0;  // index of this joint's first value within a frame
  bool end_site = false;
};

/// A parsed BVH file.
struct Bvh {
  std::vector<BvhJoint> joints;
  int frames = 0;
  double frame_time = 0;
  int channels_per_frame = 0;
  std::vector<double> values;  // frames x channels_per_frame

  double fps() const { return 1.0 / frame_time; }
  /// Index of a joint by name, or -1.
  int find(const std::string& name) const;
  std::vector<std::string> names() const;
  /// World positions of every joint and end site, in file units. Each position channel replaces that
  /// component of the joint's offset (the convention of the Bandai Namco data and of root joints).
  Joints forward_kinematics() const;
};

Bvh parse_bvh(const std::string& text, const std::string& name);
Bvh read_bvh(const std::string& path);

}  // namespace effort
