// Which regions ride on which, and selectivity measured on real mocap under purely local control.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/selectivity_reference.h"
#include "framework/motion/region_tree.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return SkeletonDef::builtin(); }
const Grouping& regions() { return sk().effort_regions(); }
size_t region(const std::string& name) { return static_cast<size_t>(regions().index(name)); }

TEST(RegionTree, ArmsAndHeadRideOnTheSpineAndEverythingOnThePelvis) {
  auto c = carried_regions(sk(), regions());
  ASSERT_EQ(c.size(), 7u);
  for (size_t b = 0; b < 7; ++b) EXPECT_EQ(c[region("root")][b], b != region("root")) << b;
  for (const char* r : {"left_upper", "right_upper", "head"}) EXPECT_TRUE(c[region("spine")][region(r)]) << r;
  for (const char* r : {"root", "left_lower", "right_lower"}) EXPECT_FALSE(c[region("spine")][region(r)]) << r;
  // Limbs and the head are leaves: nothing rides on them, and nothing rides on itself.
  for (const char* a : {"left_lower", "right_lower", "left_upper", "right_upper", "head"})
    for (size_t b = 0; b < 7; ++b) EXPECT_FALSE(c[region(a)][b]) << a << " " << b;
}

ClipFile sample(const std::string& name) { return {name, test::samples(), read_file(test::samples() + "/" + name)}; }

TEST(SelectivityReference, ALocalChangeBarelyMovesTheRegionsNotRidingOnTheTarget) {
  SelectivityReferenceOptions o;
  o.frames = 60;
  int skipped = -1;
  Selectivity s = real_motion_selectivity(
      {sample("dataset-2_wave-both-hands_normal_001.bvh"), sample("dataset-2_walk_normal_001.bvh")}, o, &skipped);
  EXPECT_EQ(skipped, 0);
  ASSERT_EQ(s.targets.size(), 14u);
  // Through the HumanML3D round trip (the facing direction reads the shoulders, the root's turn
  // is integrated) a region not riding on the target still moves a little: in rank, noise; in
  // size, well under a percent.
  EXPECT_LT(s.uncarried_change_peak, 0.01);
  EXPECT_LT(s.uncarried_change_collective, 0.01);
  for (const auto& t : s.targets) {
    EXPECT_EQ(t.free_regions, t.target == "root" ? 0 : t.target == "spine" ? 3 : 6) << t.target;
    EXPECT_NEAR(t.requested_gain, 1.3 / 0.7, 1e-12);
  }
  // Waving in place: the waving arms follow their own pace exactly in rank, and gain about what
  // the pace asks; the pelvis carries the whole body with it.
  for (const auto& t : s.targets) {
    if (!starts_with(t.prompt.text, "dataset-2_wave")) continue;
    if (t.target == "left_upper" || t.target == "right_upper") {
      EXPECT_GT(t.by_region.peak[t.target_index].rho, 0.9) << t.target;
      EXPECT_GT(t.gain_peak, 1.4) << t.target;
      EXPECT_LT(t.others_change_peak, 0.01) << t.target;
    }
    if (t.target == "root") {
      EXPECT_GT(t.leak_peak, 0.5);
    }
  }
  YAML::Node j = YAML::Load(dump_json(s.to_json()));
  EXPECT_NEAR(j["summary"]["uncarried_change_peak"].as<double>(), s.uncarried_change_peak, 1e-9);
  EXPECT_EQ(j["per_target"][0]["free_regions"].as<int>(), 0);
}

TEST(SelectivityReference, ShortClipsAreSkippedAndBadOptionsRejected) {
  SelectivityReferenceOptions o;
  int skipped = 0;
  // 13 frames at 20 fps: under the 40 frames a motion needs.
  Selectivity s = real_motion_selectivity({sample("dataset-1_dash_normal_001.bvh")}, o, &skipped);
  EXPECT_EQ(skipped, 1);
  EXPECT_TRUE(s.targets.empty());
  o.frames = 20;
  EXPECT_NE(test::error_of([&] { real_motion_selectivity({}, o); }).find("need 2 <= min frames <= --frames"),
            std::string::npos);
  o.frames = 60;
  o.scales = {1.0};
  EXPECT_NE(test::error_of([&] { real_motion_selectivity({}, o); }).find("at least two scales"), std::string::npos);
  o.scales = {0.7, 9.0};
  EXPECT_NE(test::error_of([&] { real_motion_selectivity({}, o); }).find("scales must be in [0.25, 4]"),
            std::string::npos);
  o.scales = {0.7, 1.3};
  ClipFile broken = sample("dataset-2_walk_normal_001.bvh");
  broken.text = broken.text.substr(0, broken.text.size() / 2);
  std::string m = test::error_of([&] { real_motion_selectivity({broken}, o); });
  EXPECT_NE(m.find("dataset-2_walk_normal_001.bvh"), std::string::npos) << m;
}

}  // namespace
}  // namespace effort
