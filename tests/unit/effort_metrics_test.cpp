#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/speed_augment.h"
#include "tests/json_schema.h"

namespace effort {
namespace {

Grouping two_groups() {
  Grouping g;
  g.name = "g";
  g.group_names = {"a", "b"};
  g.groups = {{0}, {1, 2}};
  return g;
}

TEST(EffortMetrics, MatchHandComputedValues) {
  // 3 joints, 4 frames. Joint 0 moves 1, 2, 3 along x; joint 1 moves 3-4-5 steps (length 5) once;
  // joint 2 is still.
  Joints j(4, 3);
  double x = 0;
  for (int t = 0; t < 4; ++t) {
    j.at(t, 0) = {x, 0, 0};
    x += t + 1;
    j.at(t, 1) = t >= 2 ? Vec3{3, 4, 0} : Vec3{0, 0, 0};
  }
  EffortTable e = compute_effort(j, two_groups());
  EXPECT_DOUBLE_EQ(e.region("a").peak, 3);        // max of 1, 2, 3
  EXPECT_DOUBLE_EQ(e.region("a").collective, 6);  // 1 + 2 + 3
  EXPECT_DOUBLE_EQ(e.region("b").peak, 2.5);      // (5 + 0) / 2 between frames 1 and 2
  EXPECT_DOUBLE_EQ(e.region("b").collective, 2.5);
  EXPECT_EQ(e.frames, 4);
  EXPECT_EQ(test::schema_violation(e.to_json(), test::schema("effort_table")), "");
  EXPECT_EQ(e.to_json(), Json::parse("{\"fps\":20,\"frames\":4,\"groups\":{\"a\":{\"peak\":3,\"collective\":6},\"b\":{"
                                     "\"peak\":2.5,\"collective\":2.5}}}"));
}

TEST(EffortMetrics, SpeedAugmentationScalesPeakAsExpected) {
  // Uniform motion of 0.01 m/frame: dropping k frames multiplies the per-frame step by k+1,
  // inserting m frames divides it by m+1; the collective stays (about) the path length.
  Joints j(121, 1);
  for (int t = 0; t < 121; ++t) j.at(t, 0) = {0.01 * t, 0, 0};
  Grouping g;
  g.name = "one";
  g.group_names = {"all"};
  g.groups = {{0}};
  EXPECT_NEAR(compute_effort(speed_up(j, 1), g).region("all").peak, 0.02, 1e-12);
  EXPECT_NEAR(compute_effort(speed_up(j, 2), g).region("all").peak, 0.03, 1e-12);
  EXPECT_NEAR(compute_effort(slow_down(j, 1), g).region("all").peak, 0.005, 1e-12);
  EXPECT_NEAR(compute_effort(slow_down(j, 2), g).region("all").collective, 1.2, 1e-9);
  EXPECT_EQ(speed_up(j, 1).frames, 61);
  EXPECT_EQ(slow_down(j, 2).frames, 361);
}

TEST(EffortMetrics, ResampleKeepsDurationAndInterpolates) {
  Joints j(31, 1);
  for (int t = 0; t < 31; ++t) j.at(t, 0) = {static_cast<double>(t), 0, 0};
  Joints r = resample(j, 30, 20);
  ASSERT_EQ(r.frames, 21);
  EXPECT_NEAR(r.at(1, 0).x, 1.5, 1e-12);
  EXPECT_NEAR(r.at(20, 0).x, 30, 1e-12);
}

TEST(EffortMetrics, BadInputsAreRefused) {
  EXPECT_THROW(compute_effort(Joints(1, 3), two_groups()), Error);
  EXPECT_THROW(compute_effort(Joints(5, 2), two_groups()), Error);  // group uses joint 2
  EXPECT_THROW(speed_up(Joints(5, 1), 0), Error);
  EXPECT_THROW(slow_down(Joints(5, 1), -1), Error);
  EXPECT_THROW(resample(Joints(5, 1), 0, 20), Error);
}

}  // namespace
}  // namespace effort
