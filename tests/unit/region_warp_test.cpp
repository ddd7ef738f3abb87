#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "framework/core/error.h"
#include "framework/motion/bvh.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/region_hold.h"
#include "framework/motion/region_warp.h"
#include "framework/motion/retarget.h"
#include "tests/test_support.h"
#include "tests/unit/region_clip.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return test::smpl22(); }
const Grouping& regions() { return test::effort_regions(); }
int region(const std::string& name) { return test::region_index(name); }
using Clip = test::RegionClip;

bool in_region(const std::string& r, int joint) {
  const auto& g = regions().groups[static_cast<size_t>(region(r))];
  return std::find(g.begin(), g.end(), joint) != g.end();
}

TEST(RegionWarp, AFasterArmReplaysItsOwnChannelsWhileTheRestKeepsItsPace) {
  Clip c("dataset-2_wave-left-hand_active_001.bvh");
  Bvh w = warp_regions(c.bvh, c.owners, c.pace("left_upper", 2));
  const int last = c.bvh.frames - 1;
  EXPECT_EQ(w.frames, last / 2 + 1);  // ends where the arm runs out of its own motion
  const int cpf = c.bvh.channels_per_frame;
  for (size_t j = 0; j < c.bvh.joints.size(); ++j) {
    const auto& jt = c.bvh.joints[j];
    const bool arm = c.owners[j] == region("left_upper");
    for (int t = 0; t < w.frames; t += 9)
      for (size_t ch = 0; ch < jt.channels.size(); ++ch) {
        const size_t col = static_cast<size_t>(jt.first_channel) + ch;
        const double want = c.bvh.values[static_cast<size_t>(arm ? 2 * t : t) * cpf + col];
        // Equal as angles: the copy may hold the same rotation 360 degrees apart.
        EXPECT_NEAR(std::remainder(w.values[static_cast<size_t>(t) * cpf + col] - want, 360.0), 0, 1e-9)
            << jt.name << " frame " << t;
      }
  }
  // Joints outside the arm are exactly where the original had them at the same frame.
  Joints before = c.joints(c.bvh), after = c.joints(w);
  for (int t = 0; t < after.frames; t += 5)
    for (int j = 0; j < 22; ++j)
      if (!in_region("left_upper", j)) {
        EXPECT_LT(norm(after.at(t, j) - before.at(t, j)), 1e-9) << "frame " << t << " joint " << j;
      }
  // Rotations only: the skeleton keeps its bones, and the feet do what they did.
  EXPECT_LT(bone_length_excess(after, before, sk()), 1e-6);
  EXPECT_NEAR(foot_skate(after, sk()), foot_skate(before.slice(0, after.frames), sk()), 1e-12);
  // The waving arm's pace rises toward x2; the other arm keeps its own.
  EffortTable e0 = compute_effort(before, regions()), e1 = compute_effort(after, regions());
  EXPECT_GT(e1.region("left_upper").peak, 1.5 * e0.region("left_upper").peak);
  EffortTable same = compute_effort(before.slice(0, after.frames), regions());
  EXPECT_NEAR(e1.region("right_upper").peak, same.region("right_upper").peak, 1e-12);
}

TEST(RegionWarp, ASlowerRegionInterpolatesBetweenItsFrames) {
  Clip c("dataset-2_wave-left-hand_active_001.bvh");
  Bvh w = warp_regions(c.bvh, c.owners, c.pace("left_upper", 0.5));
  ASSERT_EQ(w.frames, c.bvh.frames);  // nothing is faster: the clip keeps its length
  const int cpf = c.bvh.channels_per_frame;
  const int hand = c.bvh.find("Hand_L");
  ASSERT_GE(hand, 0);
  const size_t col = static_cast<size_t>(c.bvh.joints[static_cast<size_t>(hand)].first_channel);
  for (int t : {1, 7, 33}) {
    const double a = c.bvh.values[static_cast<size_t>(t / 2) * cpf + col],
                 b = c.bvh.values[static_cast<size_t>(t / 2 + 1) * cpf + col];
    EXPECT_NEAR(w.values[static_cast<size_t>(t) * cpf + col], a + 0.5 * std::remainder(b - a, 360.0), 1e-9) << t;
    EXPECT_NEAR(w.values[static_cast<size_t>(t + 1) * cpf + col], b, 1e-9) << t;
  }
  EffortTable e0 = compute_effort(c.joints(c.bvh), regions()), e1 = compute_effort(c.joints(w), regions());
  // The waving arm at half its pace: its peak falls toward half.
  EXPECT_LT(e1.region("left_upper").peak, 0.75 * e0.region("left_upper").peak);
}

TEST(RegionWarp, RotationsInterpolateTheShortWayRound) {
  const char* text = R"(HIERARCHY
ROOT Root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  End Site
  {
    OFFSET 0 5 0
  }
}
MOTION
Frames: 2
Frame Time: 0.05
0 0 0 179 0 0
2 0 0 -179 0 0
)";
  Bvh b = parse_bvh(text, "wrap.bvh");
  Bvh w = warp_regions(b, {0, 0}, {0.5});
  ASSERT_EQ(w.frames, 2);
  EXPECT_NEAR(w.values[6 + 0], 1.0, 1e-12);                              // a position: halfway
  EXPECT_NEAR(std::remainder(w.values[6 + 3] - 180.0, 360.0), 0, 1e-9);  // 179 -> -179 passes 180, not 0
}

TEST(RegionWarp, AStepBetweenEquivalentEulerTriplesDoesNotSwingThroughAnotherPose) {
  // Rz(180) Rx(180) = Ry(180), so (z, x, y) = (180, 180, -10) is the pose (0, 0, 170): the joint
  // never moves, but the channel-wise halfway triple (90, 90, 80) is a different pose.
  const char* text = R"(HIERARCHY
ROOT Root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  End Site
  {
    OFFSET 0 0 10
  }
}
MOTION
Frames: 3
Frame Time: 0.05
0 0 0 0 0 170
0 0 0 180 180 -10
0 0 0 180 180 -10
)";
  Bvh b = parse_bvh(text, "flip.bvh");
  Joints before = b.forward_kinematics();
  ASSERT_LT(norm(before.at(1, 1) - before.at(0, 1)), 1e-9);
  Joints after = warp_regions(b, {0, 0}, {0.5}).forward_kinematics();
  ASSERT_EQ(after.frames, 3);
  for (int t = 0; t < 3; ++t) EXPECT_LT(norm(after.at(t, 1) - before.at(0, 1)), 1e-9) << "frame " << t;
}

TEST(RegionWarp, PacesOfOneChangeNothingAndBadPacesAreRejected) {
  Clip c("dataset-2_walk_normal_001.bvh");
  EXPECT_EQ(warp_regions(c.bvh, c.owners, std::vector<double>(7, 1.0)).values, c.bvh.values);
  EXPECT_EQ(warp_regions(c.bvh, c.owners, {}).values, c.bvh.values);
  for (double bad : {0.0, -1.0, 5.0, std::nan("")}) {
    std::string m = test::error_of([&] { warp_regions(c.bvh, c.owners, c.pace("head", bad)); });
    EXPECT_NE(m.find("speed must be in [0.25, 4]"), std::string::npos) << bad << ": " << m;
  }
  std::vector<int> wrong(c.owners.begin(), c.owners.end() - 1);
  EXPECT_NE(test::error_of([&] { warp_regions(c.bvh, wrong, {}); }).find("owners for"), std::string::npos);
}

/// 22 joints at rest on a line above the floor, the four foot joints at `foot_y`.
Joints standing(int frames, double foot_y) {
  Joints j(frames, 22);
  for (int t = 0; t < frames; ++t)
    for (int q = 0; q < 22; ++q) j.at(t, q) = {0.0, 0.5 + 0.05 * q, 0.0};
  for (int t = 0; t < frames; ++t)
    for (int f : {7, 10, 8, 11}) j.at(t, f).y = foot_y;
  return j;
}

TEST(Plausibility, FootSkateIsTheHorizontalSpeedOfFeetOnTheFloor) {
  Joints j = standing(11, 0.0);
  EXPECT_EQ(foot_skate(j, sk()), 0);
  // Every foot joint slides 1 cm a frame along x while on the floor (weight 1).
  for (int t = 0; t < j.frames; ++t)
    for (int f : {7, 10, 8, 11}) j.at(t, f).x = 0.01 * t;
  EXPECT_NEAR(foot_skate(j, sk()), 0.01, 1e-12);
  // Lifted 10 cm above the lowest foot joint (weight 2 - 2^2 < 0, clamped to 0) they may move freely.
  for (int t = 0; t < j.frames; ++t)
    for (int f : {10, 8, 11}) j.at(t, f).y = 0.10;
  for (int t = 0; t < j.frames; ++t) j.at(t, 7).x = 0;
  EXPECT_NEAR(foot_skate(j, sk()), 0, 1e-12);
  // At 2.5 cm the weight is 2 - sqrt(2): one of four joints sliding 1 cm a frame.
  for (int t = 0; t < j.frames; ++t) j.at(t, 10).y = 0.025;
  EXPECT_NEAR(foot_skate(j, sk()), 0.01 * (2 - std::sqrt(2.0)) / 4, 1e-12);
  EXPECT_NE(test::error_of([&] { foot_skate(Joints(3, 5), sk()); }).find("foot joint"), std::string::npos);
}

TEST(Plausibility, BoneLengthExcessIsHowFarABoneLeavesItsRange) {
  Joints a = standing(5, 0.0), b = a;
  EXPECT_EQ(bone_length_excess(b, a, sk()), 0);
  b.at(3, 21) = b.at(3, 21) + Vec3{0.0, 0.02, 0.0};  // the right wrist 2 cm further from the elbow
  const double d = norm(a.at(3, 21) - a.at(3, sk().parents[21]));
  EXPECT_NEAR(bone_length_excess(b, a, sk()), norm(b.at(3, 21) - b.at(3, sk().parents[21])) - d, 1e-12);
  EXPECT_GT(bone_length_excess(b, a, sk()), 0.015);
  EXPECT_NE(test::error_of([&] { bone_length_excess(Joints(3, 5), a, sk()); }).find("22-joint skeleton"),
            std::string::npos);
}

}  // namespace
}  // namespace effort
