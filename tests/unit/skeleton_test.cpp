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
