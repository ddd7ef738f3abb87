#include "framework/motion/region_hold.h"

#include <algorithm>

#include "framework/core/error.h"

namespace effort {

std::vector<int> bvh_region_owners(const Bvh& bvh, const RetargetMap& map, const Grouping& g) {
  std::vector<int> region_of_pick(bvh.joints.size(), -1);
  for (size_t k = 0; k < g.groups.size(); ++k)
    for (int tj : g.groups[k]) {
      if (tj < 0 || tj >= static_cast<int>(map.picks.size()))
        throw Error("grouping '" + g.name + "' uses joint " + std::to_string(tj) + " outside the retarget map");
      int a = map.picks[tj].a;
      // A joint read from two regions (shared picks) stays with the first, so holding one region
      // never freezes part of another's own chain.
      if (a >= 0 && region_of_pick[a] < 0) region_of_pick[a] = static_cast<int>(k);
    }
  std::vector<int> owners(bvh.joints.size(), -1);
  // Parents precede children in a BVH hierarchy, so one forward pass inherits owners.
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    int p = bvh.joints[j].parent;
    owners[j] = region_of_pick[j] >= 0 ? region_of_pick[j] : (p >= 0 ? owners[p] : -1);
  }
  return owners;
}

Bvh hold_regions_still(const Bvh& bvh, const std::vector<int>& owners, const std::vector<int>& regions) {
  if (owners.size() != bvh.joints.size())
    throw Error("hold_regions_still: " + std::to_string(owners.size()) + " owners for " +
                std::to_string(bvh.joints.size()) + " joints");
  Bvh out = bvh;
  if (bvh.frames < 1) return out;
  const int c = bvh.channels_per_frame;
  for (size_t j = 0; j < bvh.joints.size(); ++j) {
    if (std::find(regions.begin(), regions.end(), owners[j]) == regions.end()) continue;
    const BvhJoint& jt = bvh.joints[j];
    for (size_t ch = 0; ch < jt.channels.size(); ++ch) {
      const int col = jt.first_channel + static_cast<int>(ch);
      for (int f = 1; f < bvh.frames; ++f) out.values[static_cast<size_t>(f) * c + col] = bvh.values[col];
    }
  }
  return out;
}

}  // namespace effort
