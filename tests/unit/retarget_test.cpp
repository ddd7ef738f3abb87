#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/motion/bvh.h"
#include "framework/motion/retarget.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return SkeletonDef::builtin(); }

std::string resources_preset_with(const std::string& from, const std::string& to) {
  std::string y = preset_yaml("bandai");
  y.replace(y.find(from), from.size(), to);
  return y;
}

TEST(Retarget, BandaiClipMapsToSmpl22InMetresYUp) {
  Bvh b = read_bvh(test::samples() + "/dataset-2_walk_normal_001.bvh");
  Joints j = bvh_to_skeleton(b, "bandai", sk());
  ASSERT_EQ(j.frames, b.frames);
  ASSERT_EQ(j.joints, 22);
  // Pelvis about 0.9 m up, head above it, feet near the floor.
  EXPECT_GT(j.at(0, 0).y, 0.7);
  EXPECT_LT(j.at(0, 0).y, 1.2);
  EXPECT_GT(j.at(0, 15).y, j.at(0, 0).y + 0.4);
  EXPECT_LT(j.at(0, 10).y, 0.2);
  // FK keeps rigid bones rigid: the thigh (l_hip -> l_knee) has the same length in every frame.
  double len0 = norm(j.at(0, 4) - j.at(0, 1));
  EXPECT_GT(len0, 0.3);
  for (int t = 0; t < j.frames; t += 10) EXPECT_NEAR(norm(j.at(t, 4) - j.at(t, 1)), len0, 1e-6);
}

TEST(Retarget, UnknownJointInPresetNamesTheJointAndTheFile) {
  Bvh b = read_bvh(test::samples() + "/dataset-2_walk_normal_001.bvh");
  std::string yaml = resources_preset_with("UpperLeg_L", "UpperLegg_L");
  std::string m = test::error_of([&] { RetargetMap::resolve(yaml, "my.yaml", sk(), b); });
  EXPECT_NE(m.find("my.yaml:"), std::string::npos) << m;
  EXPECT_NE(m.find("'UpperLegg_L'"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'UpperLeg_L'?"), std::string::npos) << m;
  EXPECT_THROW(RetargetMap::resolve("name: x\njoints: {pelvis: Hips}\n", "partial.yaml", sk(), b), Error);
  EXPECT_THROW(RetargetMap::resolve("joints: {pelviss: Hips}\n", "typo.yaml", sk(), b), Error);
  EXPECT_THROW(preset_yaml("bandia"), Error);
}

// A minimal CMU-style hierarchy: every joint one unit along its offset, Y up.
std::string cmu_bvh() {
  const char* names[] = {"LeftUpLeg", "RightUpLeg",   "Spine",         "LeftLeg",     "RightLeg",
                         "Spine1",    "LeftFoot",     "RightFoot",     "LeftToeBase", "RightToeBase",
                         "Neck1",     "LeftShoulder", "RightShoulder", "Head",        "LeftArm",
                         "RightArm",  "LeftForeArm",  "RightForeArm",  "LeftHand",    "RightHand"};
  std::string s =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
      "Yrotation\n";
  int n = 0;
  for (const char* name : names) {
    s += " JOINT " + std::string(name) + "\n {\n  OFFSET 0 1 " + std::to_string(n++) +
         "\n  CHANNELS 3 Zrotation Xrotation Yrotation\n }\n";
  }
  s += "}\nMOTION\nFrames: 2\nFrame Time: 0.0083333\n";
  for (int f = 0; f < 2; ++f) {
    s += "0 17.7 0 0 0 0";
    for (int i = 0; i < 20; ++i) s += " 0 0 0";
    s += "\n";
  }
  return s;
}

TEST(Retarget, CmuPresetScalesUnitsToMetres) {
  Bvh b = parse_bvh(cmu_bvh(), "cmu.bvh");
  Joints j = bvh_to_skeleton(b, "cmu", sk());
  EXPECT_NEAR(j.at(0, 0).y, 17.7 * 0.056444, 1e-9);
  // spine2 lies halfway between Spine (z=2) and Spine1 (z=5).
  EXPECT_NEAR(j.at(0, 6).z, 3.5 * 0.056444, 1e-9);
}

}  // namespace
}  // namespace effort
