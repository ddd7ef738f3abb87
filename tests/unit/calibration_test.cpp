// The calibration ladder (framework/eval/degradations.h) on small synthetic motions, the checks
// written from its rows (framework/eval/calibration.h), and the reader of a folder of another
// system's motions with its bad inputs (framework/eval/motion_folder.h).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/eval/calibration.h"
#include "framework/eval/degradations.h"
#include "framework/eval/motion_folder.h"
#include "framework/motion/joints.h"
#include "framework/motion/npy.h"
#include "framework/motion/plausibility.h"
#include "tests/test_support.h"
#include "tests/unit/rest_pose.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return SkeletonDef::builtin(); }

/// The rest pose on the floor, walking along z, its arms and left leg swinging at `hz` with
/// amplitude `amp` (metres).
Joints swinging(int frames, double hz, double amp, double phase) {
  Joints j = test::rest_pose(frames);
  for (int t = 0; t < frames; ++t) {
    const double s = amp * std::sin(2 * M_PI * hz * t / 20.0 + phase);
    for (int q = 0; q < j.joints; ++q) {
      Vec3& p = j.at(t, q);
      p += Vec3{0, 0, 0.01 * t};
      if (q == 18 || q == 20) p += Vec3{0, 0, s};       // left elbow and wrist
      if (q == 19 || q == 21) p += Vec3{0, 0, -s};      // right
      if (q == 7 || q == 10) p += Vec3{0, 0, 0.5 * s};  // left ankle and foot
    }
  }
  return j;
}

std::vector<Joints> fixture() {
  std::vector<Joints> out;
  for (int k = 0; k < 24; ++k) out.push_back(swinging(60, 0.5 + 0.1 * k, 0.05 + 0.01 * (k % 5), 0.3 * k));
  return out;
}

/// A set of `motions` scored against the fixture, as a generated row is: the embeddings (which a
/// learned evaluator would give) are held at the reference's own, so only the joints differ.
QualityRow score_joints(const std::vector<Joints>& motions, const QualityReference& ref, const Embeddings& emb) {
  QualitySet set;
  set.name = "fixture";
  std::vector<MotionMeasures> m;
  for (const auto& j : motions) m.push_back(measure_motion(j, sk()));
  set.motions = {emb};
  set.texts = {emb};
  set.measures = {m};
  QualityOptions o;
  o.batch = 8;
  return score_quality(set, ref, o);
}

TEST(Calibration, NoiseRaisesFidKStepByStep) {
  const auto real = fixture();
  Embeddings emb;
  std::vector<MotionMeasures> measures;
  std::vector<std::string> keys;
  for (size_t i = 0; i < real.size(); ++i) {
    emb.push_back({static_cast<float>(i % 4), static_cast<float>(i % 3), static_cast<float>(i) / 10});
    measures.push_back(measure_motion(real[i], sk()));
    keys.push_back("k" + std::to_string(i));
  }
  const QualityReference ref = quality_reference(emb, measures, keys);
  EXPECT_NEAR(score_joints(real, ref, emb).fid_k.mean, 0.0, 1e-6);
  double last = 0, last_jerk = 0;
  for (double cm : {0.5, 1.0, 2.0, 5.0}) {
    std::vector<Joints> noisy;
    std::mt19937_64 rng(7);
    for (const auto& j : real) noisy.push_back(add_joint_noise(j, cm / 100, rng));
    const QualityRow row = score_joints(noisy, ref, emb);
    EXPECT_GT(row.fid_k.mean, last) << cm << " cm";
    EXPECT_GT(row.jerk.mean, last_jerk) << cm << " cm";
    EXPECT_NEAR(row.fid.mean, 0.0, 1e-9);  // the embeddings did not move: only the joint metrics see it
    last = row.fid_k.mean;
    last_jerk = row.jerk.mean;
  }
  // Frozen whole bodies: every kinetic energy is 0, far from the fixture's; geometric relations
  // about speed never hold.
  std::vector<Joints> frozen;
  for (const auto& j : real) frozen.push_back(freeze_joints(j, {}, -1));
  const QualityRow still = score_joints(frozen, ref, emb);
  EXPECT_GT(still.fid_k.mean, 1.0);
  EXPECT_GT(still.fid_g.mean, 0.0);
}

TEST(Calibration, DegradationsDoWhatTheySay) {
  const Joints j = swinging(40, 1.0, 0.1, 0.0);
  std::mt19937_64 rng(3);
  EXPECT_EQ(drop_frames(j, 0.25, rng).frames, 30);
  const Joints dup = duplicate_frames(j, 0.25, rng);
  EXPECT_EQ(dup.frames, 40);  // the length is kept
  int repeats = 0;
  for (int t = 1; t < dup.frames; ++t) repeats += norm(dup.at(t, 20) - dup.at(t - 1, 20)) == 0.0;
  EXPECT_GE(repeats, 1);
  const Joints rev = reverse_time(j);
  EXPECT_EQ(norm(rev.at(0, 20) - j.at(39, 20)), 0.0);
  // A frozen left arm keeps its first-frame offset from the spine while the body walks on.
  const Joints frozen = freeze_joints(j, {13, 16, 18, 20}, 9);
  for (int t = 0; t < j.frames; ++t) {
    EXPECT_NEAR(norm((frozen.at(t, 20) - frozen.at(t, 9)) - (j.at(0, 20) - j.at(0, 9))), 0.0, 1e-12);
    EXPECT_EQ(norm(frozen.at(t, 21) - j.at(t, 21)), 0.0);  // the right arm still swings
  }
  EXPECT_EQ(change_speed(j, 1.3).frames, 31);  // 39 / 1.3 steps
  EXPECT_EQ(change_speed(j, 0.7).frames, 56);  // 39 / 0.7 = 55.7 steps
  const Joints m = mirror(j, sk());
  EXPECT_DOUBLE_EQ(m.at(5, sk().index("l_wrist")).x, -j.at(5, sk().index("r_wrist")).x);
  EXPECT_DOUBLE_EQ(m.at(5, sk().index("l_wrist")).z, j.at(5, sk().index("r_wrist")).z);
  const auto ladder = calibration_ladder(sk());
  EXPECT_EQ(ladder.size(), 4u + 3 + 3 + 1 + 3 + 2 + 2 + 1 + 3);
  const Joints slid = glide(j, 0.02);
  EXPECT_NEAR(slid.at(10, 7).x - j.at(10, 7).x, 0.2, 1e-12);
  EXPECT_GT(measure_plausibility(slid, sk()).foot_skate, measure_plausibility(j, sk()).foot_skate);
  for (const auto& d : ladder) EXPECT_GE(d.apply(j, rng).frames, 20) << d.family << " " << d.level;
}

TEST(Calibration, ChecksNeedOrderAndAGapPastTheFloor) {
  RealFloor floor;
  floor.row.fid = Interval{0.10, 0, 0.01, 20};
  floor.row.top1 = Interval{0.95, 0, 0.01, 20};
  auto row = [](double fid, double top1) {
    QualityRow r;
    r.fid.mean = fid;
    r.top1.mean = top1;
    return r;
  };
  const std::vector<CalibrationRow> rows = {{"noise", "1", 1, row(0.05, 0.96)},
                                            {"noise", "2", 2, row(0.12, 0.95)},
                                            {"noise", "3", 3, row(0.20, 0.94)},  // FID 10 sd past; top-1 1 sd
                                            {"swap", "1", 1, row(0.09, 0.50)}};
  const auto checks = calibration_checks(rows, floor);
  auto find = [&](const std::string& metric, const std::string& family) {
    for (const auto& c : checks)
      if (c.metric == metric && c.family == family) return c;
    ADD_FAILURE() << metric << " " << family;
    return CalibrationCheck{};
  };
  EXPECT_TRUE(find("fid", "noise").ordered);
  EXPECT_TRUE(find("top1", "noise").monotone);
  EXPECT_FALSE(find("top1", "noise").beyond_floor);  // 0.94 is not 3 sd below 0.95
  EXPECT_FALSE(find("fid", "swap").ordered);         // below the floor
  EXPECT_TRUE(find("top1", "swap").ordered);         // lower is worse
  EXPECT_EQ(find("fid", "noise").values, (std::vector<double>{0.05, 0.12, 0.20}));
  // Not monotone: worse, then better.
  const auto bumpy = calibration_checks({{"f", "1", 1, row(0.5, 0.9)}, {"f", "2", 2, row(0.4, 0.9)}}, floor);
  EXPECT_FALSE(bumpy[0].monotone);
}

class MotionFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tmp_.path();
    for (int k = 0; k < 3; ++k)
      write_npy(dir_ + "/m" + std::to_string(k) + ".npy", to_array(swinging(41, 1.0, 0.1, k)));
    write_file_atomic(dir_ + "/captions.tsv", "m0\ta person waves\nm1\ta person walks\r\n\nm2\ta person waves\n");
  }
  std::string why(int multiple = 4) {
    return test::error_of([&] { read_motion_folder(dir_, multiple, 8, 196); });
  }
  test::TempDir tmp_;
  std::string dir_;
};

TEST_F(MotionFolderTest, ReadsJointsAndFeaturesWithTheirCaptions) {
  // Joints of 41 frames give 40 feature frames, cut to a multiple of 8.
  write_npy(dir_ + "/m1.npy", read_motion_folder(dir_, 4, 8, 196)[0].features);  // a features file reads as well
  const auto m = read_motion_folder(dir_, 8, 8, 196);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].name, "m0");
  EXPECT_EQ(m[1].caption, "a person walks");
  for (const auto& x : m) EXPECT_EQ(x.features.shape, (std::vector<size_t>{40, 263}));
}

TEST_F(MotionFolderTest, BadFoldersAreErrorsNamingTheFile) {
  write_file_atomic(dir_ + "/captions.tsv", "m0 a person waves\n");
  EXPECT_NE(why().find("captions.tsv:1: expected NAME<TAB>caption"), std::string::npos) << why();
  write_file_atomic(dir_ + "/captions.tsv", "m0\ta\nm0\tb\n");
  EXPECT_NE(why().find("captions.tsv:2: m0 is given a caption twice"), std::string::npos) << why();
  write_file_atomic(dir_ + "/captions.tsv", "m0\ta\nm1\tb\nm2\tc\nm9\td\n");
  EXPECT_NE(why().find("captions.tsv:4: a caption for m9.npy, which is not in the folder"), std::string::npos) << why();
  write_file_atomic(dir_ + "/captions.tsv", "m0\ta\nm1\tb\n");
  EXPECT_NE(why().find("m2.npy: has no caption in"), std::string::npos) << why();
  write_file_atomic(dir_ + "/captions.tsv", "../m0\ta\n");
  EXPECT_NE(why().find("is not a plain file name"), std::string::npos) << why();
  write_file_atomic(dir_ + "/captions.tsv", "m0\t \n");
  EXPECT_NE(why().find("the caption of m0 is empty"), std::string::npos) << why();
  write_file_atomic(dir_ + "/captions.tsv", "m0\ta\nm1\tb\nm2\tc\n");
  EXPECT_NE(why(64).find("fewer than the 64 the evaluator scores"), std::string::npos) << why(64);
  // Wrong shapes and NaN are refused by the one motion-file reader, naming the file.
  NdArray bad;
  bad.shape = {20, 21, 3};
  bad.data.assign(20 * 21 * 3, 0.0);
  write_npy(dir_ + "/m2.npy", bad);
  EXPECT_NE(why().find("m2.npy"), std::string::npos) << why();
  NdArray nan = to_array(swinging(41, 1.0, 0.1, 0));
  nan.data[100] = std::nan("");
  write_npy(dir_ + "/m2.npy", nan);
  EXPECT_NE(why().find("m2.npy"), std::string::npos) << why();
  write_npy(dir_ + "/m2.npy", to_array(swinging(kFolderMotionMaxFrames + 2, 1.0, 0.1, 0)));
  EXPECT_NE(why().find("m2.npy"), std::string::npos) << why();  // too long to make features of
  std::filesystem::remove(dir_ + "/captions.tsv");
  EXPECT_NE(why().find("captions.tsv: missing"), std::string::npos) << why();
  EXPECT_NE(test::error_of([] { read_motion_folder("/nonexistent-folder", 4, 8, 196); }).find("not a folder"),
            std::string::npos);
}

}  // namespace
}  // namespace effort
