// The Laban descriptors against hand-computed motions.
#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/eval/laban.h"

namespace effort {
namespace {

TEST(Laban, ConstantVelocityHasWeightButNoAccelerationOrJerk) {
  // Two joints moving along x at 0.1 m/frame: 2 m/s each at 20 fps.
  Joints j(6, 2);
  for (int t = 0; t < 6; ++t) {
    j.at(t, 0) = {0.1 * t, 0, 0};
    j.at(t, 1) = {0.1 * t, 1, 0};
  }
  LabanEffort e = laban_effort(j, 20);
  EXPECT_NEAR(e.weight, 2 * 2.0 * 2.0, 1e-9);  // sum over joints of |v|^2
  EXPECT_NEAR(e.time, 0, 1e-9);
  EXPECT_NEAR(e.flow, 0, 1e-9);
}

TEST(Laban, AQuadraticPathHasConstantAccelerationAndOneJerkAtAStart) {
  // One joint: x = t^2 / 100 (frames) for t < 4, then held: a = 0.02 m/frame^2 = 8 m/s^2 at
  // 20 fps, and the stop gives a jerk.
  Joints j(6, 1);
  double xs[] = {0, 0.01, 0.04, 0.09, 0.09, 0.09};
  for (int t = 0; t < 6; ++t) j.at(t, 0) = {xs[t], 0, 0};
  LabanEffort e = laban_effort(j, 20);
  // Velocities (m/s): 0.2, 0.6, 1.0, 0, 0 -> weight = 1.0^2.
  EXPECT_NEAR(e.weight, 1.0, 1e-9);
  // Accelerations: 8, 8, -20, 0 -> peak |a| = 20.
  EXPECT_NEAR(e.time, 20, 1e-9);
  // Jerks: 0, -560, 400 -> peak 560.
  EXPECT_NEAR(e.flow, 560, 1e-9);
  // The same path at half the frame rate (twice as slow): velocity^2, acceleration and jerk
  // scale by 1/4, 1/4 and 1/8.
  LabanEffort slow = laban_effort(j, 10);
  EXPECT_NEAR(slow.weight, e.weight / 4, 1e-9);
  EXPECT_NEAR(slow.time, e.time / 4, 1e-9);
  EXPECT_NEAR(slow.flow, e.flow / 8, 1e-9);
}

TEST(Laban, TooShortIsAClearError) {
  Joints j(3, 22);
  EXPECT_THROW(laban_effort(j), Error);
}

}  // namespace
}  // namespace effort
