#pragma once
// Holding body regions still in a BVH clip: the joints a region owns keep their first frame's
// local channels, so the region moves only as the body carrying it moves. `data prepare` adds
// such copies so that the model sees near-zero effort in a region next to normal motion elsewhere,
// which is what a request like `--region right_upper=0` asks for.
#include <vector>

#include "framework/motion/bvh.h"
#include "framework/motion/retarget.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// For each BVH joint, the region (index into `g.groups`) that owns it, or -1: the region of the
/// nearest ancestor-or-self from which a target joint is read. Fingers thus belong to the arm and
/// the chest joint to the spine, while the arms hanging off the chest keep their own region.
std::vector<int> bvh_region_owners(const Bvh& bvh, const RetargetMap& map, const Grouping& g);

/// A copy of `bvh` in which every joint owned by one of `regions` keeps its frame-0 channels.
Bvh hold_regions_still(const Bvh& bvh, const std::vector<int>& owners, const std::vector<int>& regions);

}  // namespace effort
