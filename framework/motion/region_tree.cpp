#include "framework/motion/region_tree.h"

#include "framework/core/error.h"

namespace effort {

std::vector<std::vector<bool>> carried_regions(const SkeletonDef& sk, const Grouping& g) {
  const size_t n = g.groups.size();
  std::vector<int> region_of(static_cast<size_t>(sk.num_joints()), -1);
  for (size_t k = 0; k < n; ++k)
    for (int j : g.groups[k]) {
      if (j < 0 || j >= sk.num_joints())
        throw Error("grouping '" + g.name + "' uses joint " + std::to_string(j) + " of a " +
                    std::to_string(sk.num_joints()) + "-joint skeleton");
      // In an overlapping grouping (salad_effective) "rides on" has no single answer.
      if (region_of[static_cast<size_t>(j)] >= 0)
        throw Error("carried_regions: grouping '" + g.name + "' puts joint " + std::to_string(j) +
                    " in two regions; it needs disjoint regions");
      region_of[static_cast<size_t>(j)] = static_cast<int>(k);
    }
  std::vector<std::vector<bool>> carried(n, std::vector<bool>(n, false));
  for (size_t b = 0; b < n; ++b)
    for (int j : g.groups[b])
      for (int p = sk.parents[static_cast<size_t>(j)]; p >= 0; p = sk.parents[static_cast<size_t>(p)]) {
        const int a = region_of[static_cast<size_t>(p)];
        if (a >= 0 && static_cast<size_t>(a) != b) carried[static_cast<size_t>(a)][b] = true;
      }
  return carried;
}

}  // namespace effort
