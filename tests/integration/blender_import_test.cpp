// The BVH the exporter writes, imported by Blender itself (tools/blender_bvh_check.py): the
// armature must reproduce the joints it came from, and each single-child bone's IK rotation must
// point it at its child. Needs Debian's blender, which `tools/setup.sh --test` installs.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(BlenderImport, ReproducesTheJointsAndPointsEveryChainBoneAtItsChild) {
  if (test::run_command("command -v blender") != 0) {
    if (test::in_ci()) FAIL() << "prerequisite missing under CI=true: blender (tools/setup.sh --test installs it)";
    GTEST_SKIP() << "blender is not installed (tools/setup.sh --test installs it)";
  }
  test::TempDir d;
  const std::string joints = test::hml_sample() + "/new_joints/012314.npy";
  std::string out;
  ASSERT_EQ(test::run_cli("motion export " + joints + " --bvh " + (d / "m.bvh"), &out), 0) << out;
  const SkeletonDef& sk = SkeletonDef::builtin();
  std::string names;
  for (const auto& n : sk.joints) names += (names.empty() ? "" : ",") + n;
  ASSERT_EQ(test::run_command("blender -b --factory-startup --python " + std::string(EFFORT_SOURCE_DIR) +
                                  "/tools/blender_bvh_check.py -- " + (d / "m.bvh") + " " + joints + " " + names,
                              &out),
            0)
      << out;
  const std::string tag = "BLENDER_BVH_CHECK ";
  size_t at = out.find(tag);
  ASSERT_NE(at, std::string::npos) << out;
  YAML::Node r = YAML::Load(out.substr(at + tag.size(), out.find('\n', at) - at - tag.size()));  // JSON is YAML
  const int64_t frames = read_npy(joints).shape.at(0);
  EXPECT_EQ(r["bones"].as<int>(), sk.num_joints());
  EXPECT_EQ(r["fps"].as<double>(), 20.0);
  EXPECT_EQ(r["frames"].as<int64_t>(), frames);
  EXPECT_LT(r["max_position_error_m"].as<double>(), 1e-4) << out;
  // Every joint with one child: 15 of SMPL-22's (the pelvis and spine3 have three, five are leaves).
  ASSERT_EQ(r["max_bone_direction_error_deg"].size(), 15u) << out;
  for (const auto& kv : r["max_bone_direction_error_deg"])
    EXPECT_LT(kv.second.as<double>(), 0.5) << kv.first.as<std::string>() << " in " << out;
}

}  // namespace
}  // namespace effort
