#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/motion/bvh.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/region_hold.h"
#include "framework/motion/retarget.h"
#include "tests/test_support.h"
#include "tests/unit/region_clip.h"

namespace effort {
namespace {

const Grouping& regions() { return test::effort_regions(); }
int region(const std::string& name) { return test::region_index(name); }
using Clip = test::RegionClip;

TEST(RegionHold, EveryBvhJointBelongsToTheRegionOfItsNearestMappedAncestor) {
  Clip c("dataset-2_wave-left-hand_active_001.bvh");
  auto owner = [&](const char* joint) { return c.owners.at(static_cast<size_t>(c.bvh.find(joint))); };
  EXPECT_EQ(owner("joint_Root"), -1);  // above the pelvis: nothing maps to it
  EXPECT_EQ(owner("Hips"), region("root"));
  EXPECT_EQ(owner("Chest"), region("spine"));
  EXPECT_EQ(owner("Shoulder_L"), region("left_upper"));
  EXPECT_EQ(owner("Hand_L"), region("left_upper"));
  EXPECT_EQ(owner("Hand_R"), region("right_upper"));
  EXPECT_EQ(owner("Head"), region("head"));
  EXPECT_EQ(owner("Toes_L"), region("left_lower"));
}

TEST(RegionHold, HeldArmIsRigidAndStillWhileTheRestIsUntouched) {
  Clip c("dataset-2_wave-left-hand_active_001.bvh");
  Bvh held = hold_regions_still(c.bvh, c.owners, {region("left_upper")});
  Joints before = c.joints(c.bvh), after = c.joints(held);
  ASSERT_EQ(after.frames, before.frames);
  // Every joint outside the left arm is where it was: its channels were not touched.
  for (int t = 0; t < before.frames; t += 7)
    for (int j = 0; j < 22; ++j) {
      auto& g = regions().groups[static_cast<size_t>(region("left_upper"))];
      if (std::find(g.begin(), g.end(), j) != g.end()) continue;
      EXPECT_LT(norm(after.at(t, j) - before.at(t, j)), 1e-9) << "frame " << t << " joint " << j;
    }
  // The arm keeps its frame-0 shape: collar to wrist distance is constant.
  double d0 = norm(after.at(0, 20) - after.at(0, 13));
  for (int t = 0; t < after.frames; t += 5) EXPECT_NEAR(norm(after.at(t, 20) - after.at(t, 13)), d0, 1e-9);
  // The waving arm's effort collapses; the other arm's effort is exactly the same.
  EffortTable e0 = compute_effort(before, regions()), e1 = compute_effort(after, regions());
  // What is left is the chest's own sway carrying the arm (this is an energetic take).
  EXPECT_LT(e1.region("left_upper").peak, 0.5 * e0.region("left_upper").peak);
  EXPECT_LT(e1.region("left_upper").collective, 0.5 * e0.region("left_upper").collective);
  EXPECT_NEAR(e1.region("right_upper").peak, e0.region("right_upper").peak, 1e-12);
  EXPECT_NEAR(e1.region("head").collective, e0.region("head").collective, 1e-9);
}

TEST(RegionHold, HoldingNothingOrAnUnownedRegionChangesNothing) {
  Clip c("dataset-2_walk_normal_001.bvh");
  EXPECT_EQ(hold_regions_still(c.bvh, c.owners, {}).values, c.bvh.values);
  EXPECT_EQ(hold_regions_still(c.bvh, c.owners, {99}).values, c.bvh.values);
}

TEST(RegionHold, OwnersOfAnotherClipAreRejected) {
  Clip c("dataset-2_walk_normal_001.bvh");
  std::vector<int> wrong(c.owners.begin(), c.owners.end() - 1);
  std::string m = test::error_of([&] { hold_regions_still(c.bvh, wrong, {0}); });
  EXPECT_NE(m.find("owners for"), std::string::npos) << m;
}

}  // namespace
}  // namespace effort
