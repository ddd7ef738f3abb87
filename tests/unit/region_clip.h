#pragma once
// A real sample clip with its retarget map and the region that owns each BVH joint: the fixture
// of the tests that hold or warp body regions.
#include <string>
#include <vector>

#include "framework/motion/bvh.h"
#include "framework/motion/region_hold.h"
#include "framework/motion/retarget.h"
#include "tests/test_support.h"

namespace effort::test {

inline const SkeletonDef& smpl22() { return SkeletonDef::builtin(); }
inline const Grouping& effort_regions() { return smpl22().effort_regions(); }
inline int region_index(const std::string& name) { return effort_regions().index(name); }

struct RegionClip {
  Bvh bvh;
  RetargetMap map;
  std::vector<int> owners;
  explicit RegionClip(const std::string& file)
      : bvh(read_bvh(samples() + "/" + file)),
        map(RetargetMap::resolve(preset_yaml("bandai"), "bandai", smpl22(), bvh)),
        owners(bvh_region_owners(bvh, map, effort_regions())) {}
  Joints joints(const Bvh& b) const { return map.apply(b.forward_kinematics()); }
  /// Every region at pace 1 but `region`, at `s`.
  std::vector<double> pace(const std::string& region, double s) const {
    std::vector<double> v(effort_regions().groups.size(), 1.0);
    v[static_cast<size_t>(region_index(region))] = s;
    return v;
  }
};

}  // namespace effort::test
