#include <gtest/gtest.h>

#include <set>

#include "framework/core/error.h"
#include "framework/motion/skeleton.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(Skeleton, Smpl22IsBuiltInWithHumanML3DChains) {
  const SkeletonDef& s = SkeletonDef::builtin("smpl22");
  EXPECT_EQ(s.num_joints(), 22);
  EXPECT_EQ(s.index("l_wrist"), 20);
  EXPECT_EQ(s.chains.size(), 5u);
  EXPECT_EQ(s.face[0], 2);
  EXPECT_THROW(s.index("l_wirst"), Error);
}

// What rides on what in world space, read off SMPL-22's parents: the pelvis carries every other
// region, the spine (spine3 is the collars' and the neck's parent) the arms and the head, and a
// leg, an arm or the head carries nothing. A table with a cycle ends.
TEST(Skeleton, RegionsRideOnTheRegionsAboveThemInTheTree) {
  const SkeletonDef& s = SkeletonDef::builtin("smpl22");
  const Grouping& g = s.effort_regions();
  auto riders = [&](const std::string& carrier) { return g.riding_on(g.index(carrier), s.parents); };
  //                                          root   l_low  r_low  spine  l_up   r_up   head
  EXPECT_EQ(riders("root"), (std::vector<bool>{false, true, true, true, true, true, true}));
  EXPECT_EQ(riders("spine"), (std::vector<bool>{false, false, false, false, true, true, true}));
  for (const char* none : {"left_lower", "right_lower", "left_upper", "right_upper", "head"})
    EXPECT_EQ(riders(none), std::vector<bool>(7, false)) << none;
  EXPECT_EQ(g.riding_on(7, s.parents), std::vector<bool>(7, false));
  // A table with a cycle (the pelvis under the head): a carrier off the cycle walks it up to n
  // steps and ends; one on it carries the rest as before.
  std::vector<int> cyclic = s.parents;
  cyclic[0] = 15;
  EXPECT_EQ(g.riding_on(g.index("left_upper"), cyclic), std::vector<bool>(7, false));
  EXPECT_TRUE(g.riding_on(g.index("head"), cyclic)[static_cast<size_t>(g.index("left_lower"))]);
}

TEST(Skeleton, TheGroundCarriersAreTheRegionsHoldingAFoot) {
  const SkeletonDef& sk = SkeletonDef::builtin();
  const Grouping& g = sk.effort_regions();
  const std::vector<bool> c = sk.ground_carriers();
  ASSERT_EQ(c.size(), g.groups.size());
  for (size_t k = 0; k < c.size(); ++k)
    EXPECT_EQ(c[k], g.group_names[k] == "left_lower" || g.group_names[k] == "right_lower") << g.group_names[k];
  // A skeleton whose feet are not named carries nothing: an edit of its root frees no other region.
  SkeletonDef footless = sk;
  footless.feet_left.clear(), footless.feet_right.clear();
  for (bool b : footless.ground_carriers()) EXPECT_FALSE(b);
}

TEST(Skeleton, DefaultGroupingIsADisjointCoverOfAll22Joints) {
  const Grouping& g = SkeletonDef::builtin().effort_regions();
  EXPECT_EQ(SkeletonDef::builtin().effort_grouping, g.name);
  ASSERT_EQ(g.group_names, (std::vector<std::string>{"root", "left_lower", "right_lower", "spine", "left_upper",
                                                     "right_upper", "head"}));
  std::set<int> seen;
  size_t total = 0;
  for (const auto& grp : g.groups) {
    total += grp.size();
    seen.insert(grp.begin(), grp.end());
  }
  EXPECT_EQ(total, 22u);
  EXPECT_EQ(seen.size(), 22u);
  EXPECT_EQ(g.groups[g.index("left_upper")], (std::vector<int>{13, 16, 18, 20}));
}

TEST(Skeleton, SaladEffectiveGroupsOverlap) {
  const Grouping& g = SkeletonDef::builtin().grouping("salad_effective");
  EXPECT_EQ(g.groups[g.index("spine")], (std::vector<int>{0, 1, 2, 3, 6, 9, 12, 13, 14}));
  EXPECT_THROW(SkeletonDef::builtin().grouping("smpl_regions"), Error);
}

TEST(Skeleton, MalformedDefinitionsAreRefused) {
  EXPECT_THROW(SkeletonDef::parse("name: x\n", "s.yaml"), Error);
  EXPECT_THROW(SkeletonDef::parse("[", "s.yaml"), Error);
  EXPECT_THROW(
      SkeletonDef::parse(
          "name: x\njoints: [a, b]\nparents: [-1, 5]\nkinematic_chain: [[0, 1]]\nraw_offsets: [[0,0,0],[1,0,0]]\n"
          "reference_bone_lengths: [0, 1]\nface_joints: [0, 1, 0, 1]\nleg_joints: [1, 1]\nfeet: {left: [1], right: "
          "[1]}\n",
          "s.yaml"),
      Error);
}

// The effort regions are the skeleton's to name: its `effort_grouping`, or its only grouping.
TEST(Skeleton, TheEffortGroupingIsNamedByTheSkeleton) {
  const std::string base =
      "name: x\njoints: [a, b]\nparents: [-1, 0]\nkinematic_chain: [[0, 1]]\nraw_offsets: [[0,0,0],[1,0,0]]\n"
      "reference_bone_lengths: [0, 1]\nface_joints: [0, 1, 0, 1]\nleg_joints: [1, 1]\nfeet: {left: [1], right: [1]}\n";
  const std::string two = "groupings:\n  p: {groups: {top: [0], bottom: [1]}}\n  q: {groups: {all: [0, 1]}}\n";
  EXPECT_EQ(
      SkeletonDef::parse(base + "groupings:\n  p: {groups: {top: [0], bottom: [1]}}\n", "s.yaml").effort_regions().name,
      "p");
  EXPECT_EQ(SkeletonDef::parse(base + "effort_grouping: q\n" + two, "s.yaml").effort_regions().group_names,
            (std::vector<std::string>{"all"}));
  const SkeletonDef unnamed = SkeletonDef::parse(base + two, "s.yaml");
  EXPECT_NE(test::error_of([&] { unnamed.effort_regions(); }).find("names no effort_grouping (one of: p, q)"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] {
              SkeletonDef::parse(base + "effort_grouping: r\n" + two, "s.yaml");
            }).find("s.yaml: effort_grouping 'r' is not one of its groupings (p, q)"),
            std::string::npos);
}

}  // namespace
}  // namespace effort
