#pragma once
// Per-region time warps of a BVH clip: the joints a region owns replay their own local channels
// faster or slower than the rest of the body. Speed variants scale every region together, so a
// model trained on them alone reads any region's effort as "the whole body's pace"; copies in which
// one region keeps its pace while another changes show it that regions vary independently.
#include <vector>

#include "framework/motion/bvh.h"

namespace effort {

/// A copy of `bvh` in which the joints owned by region g (see `bvh_region_owners`) replay their
/// local channels at `speed[g]` times the clip's pace (1, or a region past the end of `speed`,
/// leaves them as they are). Frame t of a warped region reads its channels at time t * speed,
/// interpolated (rotations the short way round; a step between two equivalent Euler triples takes the
/// nearer frame's). The copy ends where the fastest region
/// runs out of its own motion, so no region ever holds or loops. Speeds must be in [0.25, 4].
Bvh warp_regions(const Bvh& bvh, const std::vector<int>& owners, const std::vector<double>& speed);

}  // namespace effort
