// Mean joint distances between two motions, in world space and relative to the root.
#include <gtest/gtest.h>

#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {
namespace {

TEST(JointDistance, WorldAndRootRelativeAgainstHandComputedValues) {
  Joints a(2, 3), b(2, 3);
  for (int t = 0; t < 2; ++t)
    for (int j = 0; j < 3; ++j) {
      a.at(t, j) = {static_cast<double>(j), static_cast<double>(t), 0};
      b.at(t, j) = a.at(t, j);
    }
  // b travels 3 m further along x in frame 1 (every joint rides on the root), and joint 2 is
  // 4 m higher in frame 0.
  for (int j = 0; j < 3; ++j) b.at(1, j).x += 3;
  b.at(0, 2).y += 4;
  // World: joint 1 is 0 m and 3 m away (mean 1.5); joint 2 is 4 m and 3 m away.
  EXPECT_DOUBLE_EQ(mean_joint_distance(a, b, {1}), 1.5);
  EXPECT_DOUBLE_EQ(mean_joint_distance(a, b, {1, 2}), (0 + 3 + 4 + 3) / 4.0);
  // Relative to the root the travel is gone: only joint 2's 4 m in frame 0 is left.
  EXPECT_DOUBLE_EQ(mean_local_joint_distance(a, b, {1}), 0.0);
  EXPECT_DOUBLE_EQ(mean_local_joint_distance(a, b, {1, 2}), 4 / 4.0);
  // Joints out of range are left out; no joints or no common frames give 0.
  EXPECT_DOUBLE_EQ(mean_joint_distance(a, b, {1, 7, -1}), 1.5);
  EXPECT_DOUBLE_EQ(mean_joint_distance(a, b, {}), 0.0);
  EXPECT_DOUBLE_EQ(mean_joint_distance(a, Joints(0, 3), {1}), 0.0);
}

}  // namespace
}  // namespace effort

namespace effort {
namespace {

TEST(JointDistance, UntouchedJointsLeaveOutThoseAnotherGroupShares) {
  Grouping g;
  g.group_names = {"a", "b", "c"};
  g.groups = {{0, 1}, {1, 2}, {3}};
  // b changes: a keeps 0 only (1 is shared with b), c keeps 3.
  EXPECT_EQ(g.joints_only_in({true, false, true}), (std::vector<int>{0, 3}));
  EXPECT_EQ(g.joints_only_in({true, true, true}), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_TRUE(g.joints_only_in({false, false, false}).empty());
}

}  // namespace
}  // namespace effort
