// The hand-made descriptors behind FID_k, FID_g and PFC (framework/motion/motion_features.h), on
// small synthetic motions whose values are worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/error.h"
#include "framework/motion/motion_features.h"
#include "framework/motion/plausibility.h"
#include "tests/unit/rest_pose.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return SkeletonDef::builtin(); }

Joints rest(int frames) { return test::rest_pose(frames); }

TEST(KineticFeatures, ConstantVelocityIsItsSquaredSpeed) {
  // Every joint moves 0.03 m per frame along x and 0.04 along z: 1 m/s at 20 fps, no acceleration.
  Joints j = rest(8);
  for (int t = 0; t < j.frames; ++t)
    for (int q = 0; q < j.joints; ++q) j.at(t, q) += Vec3{0.03 * t, 0, 0.04 * t};
  const auto k = kinetic_features(j, 20);
  ASSERT_EQ(k.size(), 3u * 22);
  for (int q = 0; q < 22; ++q) {
    EXPECT_NEAR(k[3 * q], 1.0, 1e-6) << q;      // horizontal: (0.05 m x 20 fps)^2
    EXPECT_NEAR(k[3 * q + 1], 0.0, 1e-9) << q;  // vertical
    EXPECT_NEAR(k[3 * q + 2], 0.0, 1e-4) << q;  // acceleration
  }
}

TEST(KineticFeatures, ConstantAccelerationByHand) {
  // y = c t^2 on 3 frames: displacements c and 3c, so every window's velocity is 2c per frame and
  // the one second difference is 2c: vertical energy (2 c fps)^2, expenditure 2 c fps^2.
  const double c = 0.01, fps = 20;
  Joints j = rest(3);
  for (int t = 0; t < 3; ++t) j.at(t, 20) += Vec3{0, c * t * t, 0};
  const auto k = kinetic_features(j, fps);
  EXPECT_NEAR(k[3 * 20], 0.0, 1e-9);
  EXPECT_NEAR(k[3 * 20 + 1], std::pow(2 * c * fps, 2), 1e-6);
  EXPECT_NEAR(k[3 * 20 + 2], 2 * c * fps * fps, 1e-5);
  EXPECT_NEAR(k[3 * 21 + 1], 0.0, 1e-9);  // the other wrist does not move
  // Too short to have an acceleration: all zero.
  for (float v : kinetic_features(rest(2))) EXPECT_EQ(v, 0.0f);
}

TEST(GeometricFeatures, RelationsHoldOnTheFramesTheyShould) {
  Joints j = rest(5);
  const auto still = geometric_features(j, sk());
  ASSERT_EQ(still.size(), static_cast<size_t>(kGeometricRelations));
  // Nothing moves: no relation about speed holds (wrists, ankles, root: 12, 13, 21, 22, 31).
  for (int k : {12, 13, 21, 22, 31}) EXPECT_EQ(still[k], 0.0f) << k;
  // The rest pose's arms hang straight (180 degrees at the elbow, outside 0..110) and its knees too.
  for (int k : {6, 7, 19, 20}) EXPECT_EQ(still[k], 0.0f) << k;
  // Frames 2 and 3 lift the left leg's ankle and foot by 0.5 m (1.2 humerus lengths is 0.31 m):
  // "left foot raised" (17) holds on 2 of the 4 frames 1..4, the right one (16) on none.
  for (int t : {2, 3})
    for (int q : {7, 10}) j.at(t, q) += Vec3{0, 0.5, 0};
  const auto raised = geometric_features(j, sk());
  EXPECT_NEAR(raised[17], 0.5, 1e-6);
  EXPECT_EQ(raised[16], 0.0f);
  // The ankle's jump of 0.5 m in one frame at 20 fps is 10 m/s, past 2.5 humerus lengths per
  // second: "left ankle fast" (22) on frames 2 and 4 (up, then down).
  EXPECT_NEAR(raised[22], 0.5, 1e-6);
  EXPECT_EQ(raised[21], 0.0f);
}

TEST(GeometricFeatures, RefusesAMotionOfAnotherSkeleton) {
  EXPECT_THROW(geometric_features(Joints(4, 21), sk()), Error);
}

TEST(PhysicalFootContact, SlidingFeetUnderAnAcceleratingBodyByHand) {
  // The body accelerates along x (root x = 0.01 t^2: the same acceleration every frame, so the
  // normalised acceleration is 1), the left foot's joints slide 0.01 m per frame and the right
  // one's 0.02: each frame scores 0.01 x 0.02 x 1, times 10^4 = 2.
  Joints j = rest(10);
  for (int t = 0; t < j.frames; ++t) {
    j.at(t, 0) += Vec3{0.01 * t * t, 0, 0};
    for (int q : sk().feet_left) j.at(t, q) += Vec3{0.01 * t, 0, 0};
    for (int q : sk().feet_right) j.at(t, q) += Vec3{0, 0, 0.02 * t};
  }
  EXPECT_NEAR(physical_foot_contact(j, sk()), 2.0, 1e-9);
  EXPECT_NEAR(measure_plausibility(j, sk()).pfc, 2.0, 1e-9);
  // One foot planted (its slower joint still): 0, however the other slides.
  Joints planted = j;
  for (int t = 0; t < j.frames; ++t) planted.at(t, sk().feet_left[0]) = rest(1).at(0, sk().feet_left[0]);
  EXPECT_NEAR(physical_foot_contact(planted, sk()), 0.0, 1e-12);
}

TEST(PhysicalFootContact, FallingIsNotPenalised) {
  // The root accelerates only downwards (gravity needs no contact): its upward part is clamped,
  // nothing is left, and the score is 0 however the feet move.
  Joints j = rest(10);
  for (int t = 0; t < j.frames; ++t) {
    j.at(t, 0) += Vec3{0, -0.01 * t * t, 0};
    for (int q : sk().feet()) j.at(t, q) += Vec3{0.05 * t, 0, 0};
  }
  EXPECT_EQ(physical_foot_contact(j, sk()), 0.0);
  EXPECT_EQ(physical_foot_contact(rest(2), sk()), 0.0);
  EXPECT_THROW(physical_foot_contact(Joints(5, 21), sk()), Error);
}

}  // namespace
}  // namespace effort
