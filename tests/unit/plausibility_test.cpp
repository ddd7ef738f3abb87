// The plausibility measures that stand beside every control number (framework/motion/plausibility.h),
// on hand-built motions whose values are known, and on a real clip.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/npy.h"
#include "framework/motion/plausibility.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return SkeletonDef::builtin(); }

/// The reference skeleton standing with its lowest foot joint at `height`, for `frames` frames.
Joints standing(int frames, double height) {
  const auto offsets = sk().reference_offsets();
  Joints j(frames, sk().num_joints());
  std::vector<Vec3> pose(static_cast<size_t>(sk().num_joints()));
  for (int q = 1; q < sk().num_joints(); ++q) pose[q] = pose[sk().parents[q]] + offsets[q];
  double low = 1e9;
  for (int f : {7, 8, 10, 11}) low = std::min(low, pose[f].y);
  for (int t = 0; t < frames; ++t)
    for (int q = 0; q < sk().num_joints(); ++q) j.at(t, q) = pose[q] + Vec3{0, height - low, 0};
  return j;
}

TEST(Plausibility, StillStandingIsPlausible) {
  Plausibility p = measure_plausibility(standing(30, 0.0), sk());
  EXPECT_EQ(p.foot_skate, 0.0);
  EXPECT_EQ(p.penetration, 0.0);
  EXPECT_EQ(p.floating, 0.0);
  EXPECT_NEAR(p.jerk, 0.0, 1e-9);
  EXPECT_NEAR(p.bone_deviation, 0.0, 1e-12);
}

TEST(Plausibility, FloorPenetrationAndFloatingByHand) {
  // Feet 2 cm under the floor: penetration 0.02 m on every frame.
  Plausibility p = measure_plausibility(standing(10, -0.02), sk());
  EXPECT_NEAR(p.penetration, 0.02, 1e-12);
  EXPECT_EQ(p.floating, 0.0);
  // Lowest foot 15 cm up: floating 10 cm beyond the 5 cm contact height.
  p = measure_plausibility(standing(10, 0.15), sk());
  EXPECT_NEAR(p.floating, 0.10, 1e-12);
  EXPECT_EQ(p.penetration, 0.0);
}

TEST(Plausibility, JerkOfACubicIsItsThirdDerivative) {
  // The right wrist moves along x as 0.001 t^3 (t in frames): its third difference is 0.006 m
  // per frame^3 everywhere, 0.006 * 20^3 = 48 m/s^3 at 20 fps; the 21 other joints are still.
  Joints j = standing(12, 0.0);
  for (int t = 0; t < j.frames; ++t) j.at(t, 21).x += 0.001 * t * t * t;
  Plausibility p = measure_plausibility(j, sk(), 20);
  EXPECT_NEAR(p.jerk, 48.0 / 22, 1e-6);
  // The bone from the elbow to the wrist now changes length, and only it.
  EXPECT_GT(p.bone_deviation, 0.0);
}

TEST(Plausibility, BoneDeviationIsTheStandardDeviationOfALength) {
  // The head moves 2 cm out along its bone and back on alternate frames: the neck-head bone
  // alternates between L and L + 0.02, a standard deviation of 0.01 over an even number of
  // frames; 21 bones.
  Joints j = standing(10, 0.0);
  const Vec3 along = normalized(j.at(0, 15) - j.at(0, 12));
  for (int t = 1; t < j.frames; t += 2) j.at(t, 15) += along * 0.02;
  Plausibility p = measure_plausibility(j, sk());
  EXPECT_NEAR(p.bone_deviation, 0.01 / 21, 1e-9);
  Plausibility m = mean_plausibility({p, measure_plausibility(standing(10, 0.0), sk())});
  EXPECT_NEAR(m.bone_deviation, 0.005 / 21, 1e-9);
  EXPECT_EQ(mean_plausibility({}).jerk, 0.0);
}

TEST(Plausibility, RealClipAndBadInput) {
  // The real HumanML3D clip: on the floor, rigid bones (its joints come from a fixed skeleton),
  // smooth at 20 fps.
  Joints j = joints_from_array(read_npy(test::hml_sample() + "/new_joints/012314.npy"), "sample", 22);
  Plausibility p = measure_plausibility(j, sk());
  EXPECT_LT(p.penetration, 0.005);
  EXPECT_LT(p.floating, 0.02);
  EXPECT_LT(p.bone_deviation, 0.005);
  EXPECT_GT(p.jerk, 0.0);
  EXPECT_LT(p.jerk, 500.0);  // 113 m/s^3 measured
  EXPECT_THROW(measure_plausibility(Joints(5, 21), sk()), Error);
}

}  // namespace
}  // namespace effort
