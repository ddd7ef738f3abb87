// HumanML3D representation against the published sample, and round trips on real Bandai clips.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/error.h"
#include "framework/motion/bvh.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/retarget.h"
#include "framework/motion/speed_augment.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return SkeletonDef::builtin("smpl22"); }

double max_diff(const Joints& a, const Joints& b, int frames) {
  double m = 0;
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < a.joints; ++j) m = std::max(m, norm(a.at(t, j) - b.at(t, j)));
  return m;
}

TEST(HumanML3D, RecoverFromRicReproducesPublishedJoints) {
  NdArray f = read_npy(test::hml_sample() + "/new_joint_vecs/012314.npy");
  Joints expected = joints_from_array(read_npy(test::hml_sample() + "/new_joints/012314.npy"), "new_joints", 22);
  Joints got = hml::recover_from_ric(f);
  ASSERT_EQ(got.frames, expected.frames);
  EXPECT_LT(max_diff(got, expected, got.frames), 1e-5);
}

TEST(HumanML3D, FeaturesOfPublishedJointsMatchPublishedFeatures) {
  // new_joints has one frame fewer than the clip the features came from, which changes the
  // temporal smoothing of the facing direction near the end: compare the first 120 rows.
  Joints j = joints_from_array(read_npy(test::hml_sample() + "/new_joints/012314.npy"), "new_joints", 22);
  NdArray ref = read_npy(test::hml_sample() + "/new_joint_vecs/012314.npy");
  hml::Features f = hml::extract_features(j, sk());
  ASSERT_EQ(f.features.shape[1], 263u);
  ASSERT_EQ(f.features.shape[0], 169u);
  double worst = 0;
  for (int t = 0; t < 120; ++t)
    for (int k = 0; k < 263; ++k)
      worst = std::max(worst, std::fabs(f.features.data[t * 263 + k] - ref.data[t * 263 + k]));
  EXPECT_LT(worst, 5e-4);
}

TEST(HumanML3D, ReferenceSkeletonMatchesThePublishedBoneLengths) {
  Joints j = joints_from_array(read_npy(test::hml_sample() + "/new_joints/012314.npy"), "new_joints", 22);
  for (int k = 1; k < 22; ++k)
    EXPECT_NEAR(norm(j.at(0, k) - j.at(0, sk().parents[k])), sk().reference_lengths[k], 2e-6) << k;
}

Joints bandai(const std::string& clip) {
  Bvh b = read_bvh(test::samples() + "/" + clip);
  return resample(bvh_to_skeleton(b, "bandai", sk()), b.fps(), 20);
}

TEST(HumanML3D, FeaturesToJointsRoundTripOnBandaiClips) {
  for (const char* clip :
       {"dataset-2_walk_normal_001.bvh", "dataset-1_kick_normal_001.bvh", "dataset-2_wave-left-hand_active_001.bvh"}) {
    hml::Features f = hml::extract_features(bandai(clip), sk());
    Joints rec = hml::recover_from_ric(f.features);
    ASSERT_EQ(rec.frames, f.global.frames - 1);
    EXPECT_LT(max_diff(rec, f.global, rec.frames), 1e-6) << clip;
    // Canonical frame: floor at 0, first root at the xz origin.
    double floor = 1e9;
    for (const auto& p : f.global.p) floor = std::min(floor, p.y);
    EXPECT_NEAR(floor, 0, 1e-9);
    EXPECT_NEAR(f.global.at(0, 0).x, 0, 1e-9);
    EXPECT_NEAR(f.global.at(0, 0).z, 0, 1e-9);
    // Bones take the reference lengths in every frame.
    for (int t = 0; t < f.global.frames; t += 17)
      for (int k = 1; k < 22; ++k)
        EXPECT_NEAR(norm(f.global.at(t, k) - f.global.at(t, sk().parents[k])), sk().reference_lengths[k], 1e-9);
  }
}

TEST(HumanML3D, FirstFrameFacesPlusZ) {
  hml::Features f = hml::extract_features(bandai("dataset-2_walk_normal_001.bvh"), sk());
  // Walking forward: after canonicalisation the root travels towards +Z.
  const Joints& g = f.global;
  EXPECT_GT(g.at(g.frames - 1, 0).z - g.at(0, 0).z, 1.0);
  EXPECT_LT(std::fabs(g.at(g.frames - 1, 0).x - g.at(0, 0).x), 0.5 * (g.at(g.frames - 1, 0).z - g.at(0, 0).z));
  // Left hip on +X.
  EXPECT_GT(g.at(0, 1).x, g.at(0, 2).x);
}

TEST(HumanML3D, NoRetargetKeepsTheClipsOwnBones) {
  Joints j = bandai("dataset-2_walk_normal_001.bvh");
  hml::FeatureOptions o;
  o.retarget = false;
  hml::Features f = hml::extract_features(j, sk(), o);
  for (int k = 1; k < 22; ++k)
    EXPECT_NEAR(norm(f.global.at(5, k) - f.global.at(5, sk().parents[k])), norm(j.at(0, k) - j.at(0, sk().parents[k])),
                1e-9);
}

TEST(HumanML3D, GaussianFilterMatchesScipySemantics) {
  // gaussian_filter1d([0,0,1,0,0], sigma=1, mode='nearest'): radius 4, symmetric weights.
  std::vector<Vec3> x(5);
  x[2].x = 1;
  auto y = hml::gaussian_filter(x, 1.0);
  double w0 = 1, w1 = std::exp(-0.5), w2 = std::exp(-2.0), w3 = std::exp(-4.5), w4 = std::exp(-8.0);
  double s = w0 + 2 * (w1 + w2 + w3 + w4);
  EXPECT_NEAR(y[2].x, w0 / s, 1e-12);
  EXPECT_NEAR(y[0].x, w2 / s, 1e-12);
  // A constant signal stays constant at the edges (mode nearest).
  std::vector<Vec3> c(7, Vec3{2, 2, 2});
  for (const auto& v : hml::gaussian_filter(c, 20)) EXPECT_NEAR(v.y, 2, 1e-12);
}

TEST(HumanML3D, BadInputsAreRefused) {
  NdArray bad;
  bad.shape = {10, 200};
  bad.data.assign(2000, 0);
  EXPECT_THROW(hml::recover_from_ric(bad), Error);
  Joints one(1, 22);
  EXPECT_THROW(hml::extract_features(one, sk()), Error);
  Joints wrong(10, 21);
  EXPECT_THROW(hml::extract_features(wrong, sk()), Error);
  NdArray j;
  j.shape = {10, 22, 2};
  j.data.assign(440, 0);
  EXPECT_THROW(joints_from_array(j, "x.npy"), Error);
}

}  // namespace
}  // namespace effort
