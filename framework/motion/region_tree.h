#pragma once
// Which body regions ride on which: effort is measured on world positions, so when a region's
// joints turn, every region hanging below it in the kinematic tree moves with it (the arms and
// head ride on the spine, everything rides on the pelvis) even if its own joints keep still.
#include <vector>

#include "framework/motion/skeleton.h"

namespace effort {

/// carried[a][b]: some joint of region b descends (strictly) from a joint of region a, and b != a.
/// The grouping's regions must be disjoint (an Error otherwise).
std::vector<std::vector<bool>> carried_regions(const SkeletonDef& sk, const Grouping& g);

}  // namespace effort
