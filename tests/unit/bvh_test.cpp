#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/motion/bvh.h"
#include "framework/motion/motion_file.h"
#include "framework/motion/skeleton.h"
#include "tests/test_support.h"

namespace effort {
namespace {

// A two-bone chain: root with position channels, a joint rotated about Z then X, an end site.
const char* kChain = R"(HIERARCHY
ROOT Root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Arm
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
1 2 3 0 0 0 0 0 0
0 0 0 90 0 0 0 90 0
)";

Vec3 at(const Joints& j, int t, int k) { return j.at(t, k); }

TEST(Bvh, ParsesHierarchyChannelsAndEndSites) {
  Bvh b = parse_bvh(kChain, "chain.bvh");
  ASSERT_EQ(b.joints.size(), 3u);
  EXPECT_EQ(b.joints[2].name, "Arm_End");
  EXPECT_TRUE(b.joints[2].end_site);
  EXPECT_EQ(b.channels_per_frame, 9);
  EXPECT_EQ(b.frames, 2);
  EXPECT_NEAR(b.fps(), 30.0, 1e-3);
}

TEST(Bvh, ForwardKinematicsMatchesHandComputedPositions) {
  Joints j = parse_bvh(kChain, "chain.bvh").forward_kinematics();
  // Frame 0: root at the position channels, no rotation.
  EXPECT_NEAR(at(j, 0, 0).x, 1, 1e-9);
  EXPECT_NEAR(at(j, 0, 1).y, 12, 1e-9);
  EXPECT_NEAR(at(j, 0, 2).y, 17, 1e-9);
  // Frame 1: root Rz(90) takes the arm offset (0,10,0) to (-10,0,0). The arm's local Rx(90) acts
  // first on the end offset: (0,5,0) -> (0,0,5), which Rz(90) leaves alone: end at (-10,0,5).
  // (The reversed composition would give (-15,0,0).)
  EXPECT_NEAR(at(j, 1, 1).x, -10, 1e-9);
  EXPECT_NEAR(at(j, 1, 1).y, 0, 1e-9);
  EXPECT_NEAR(at(j, 1, 2).x, -10, 1e-9);
  EXPECT_NEAR(at(j, 1, 2).y, 0, 1e-9);
  EXPECT_NEAR(at(j, 1, 2).z, 5, 1e-9);
}

TEST(Bvh, ChannelOrderIsHonoured) {
  // Rx(90) then Rz(90) differs from Rz(90) then Rx(90).
  std::string zx = std::string(kChain);
  std::string xz = zx;
  xz.replace(xz.find("CHANNELS 3 Zrotation Xrotation Yrotation"), 40, "CHANNELS 3 Xrotation Zrotation Yrotation");
  Joints a = parse_bvh(zx, "a").forward_kinematics();
  Joints b = parse_bvh(xz, "b").forward_kinematics();
  // Frame 1 values for the arm are (90, 0, 90) in both files but mean different axes.
  EXPECT_GT(norm(a.at(1, 2) - b.at(1, 2)), 1.0);
}

void expect_bvh_error(const std::string& text, const std::string& fragment) {
  try {
    parse_bvh(text, "bad.bvh");
    FAIL() << fragment;
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("bad.bvh:"), std::string::npos) << m;
    EXPECT_NE(m.find(fragment), std::string::npos) << m;
  }
}

TEST(Bvh, MalformedFilesNameTheLineAndProblem) {
  std::string good = kChain;
  expect_bvh_error("", "empty");
  expect_bvh_error(good.substr(0, good.size() - 3), "truncated motion data: frame 2 of 2");
  expect_bvh_error(good.substr(0, good.size() - 20), "hold at most 10 values");
  expect_bvh_error(good.substr(0, 60), "unexpected end of file");
  std::string bad_channel = good;
  bad_channel.replace(bad_channel.find("Zrotation Xrotation Yrotation\n    End"), 9, "Wrotation");
  expect_bvh_error(bad_channel, "unknown channel 'Wrotation'");
  std::string nan = good;
  nan.replace(nan.rfind("90 0\n"), 2, "nan");
  expect_bvh_error(nan, "not finite");
  std::string word = good;
  word.replace(word.rfind("90 0\n"), 2, "xx");
  expect_bvh_error(word, "expected a number");
  std::string extra = good + "1 2 3\n";
  expect_bvh_error(extra, "unexpected data after the last frame");
  std::string frames = good;
  frames.replace(frames.find("Frames: 2"), 9, "Frames: -1");
  expect_bvh_error(frames, "frame count");
  EXPECT_THROW(read_bvh("/nonexistent.bvh"), Error);
}

// A real hierarchy whose header claims 1.5 million frames but carries two: refused by what the
// bytes can hold, before a buffer the claim would size (about 860 MB) is made.
TEST(Bvh, AFrameCountTheBytesCannotHoldIsRefusedBeforeAllocating) {
  const std::string real = read_file(test::samples() + "/dataset-2_walk_normal_001.bvh");
  const size_t motion = real.find("MOTION");
  ASSERT_NE(motion, std::string::npos);
  const size_t time = real.find("Frame Time:", motion);
  const size_t first = real.find('\n', time) + 1;
  const size_t third = real.find('\n', real.find('\n', first) + 1) + 1;
  const std::string two_frames = real.substr(0, motion) + "MOTION\nFrames: 2\n" + real.substr(time, first - time) +
                                 real.substr(first, third - first);
  EXPECT_EQ(parse_bvh(two_frames, "two.bvh").frames, 2);
  std::string bomb = two_frames;
  bomb.replace(bomb.find("Frames: 2"), 9, "Frames: 1500000");
  ASSERT_LT(bomb.size(), 8000u);
  try {
    parse_bvh(bomb, "bomb.bvh");
    FAIL() << "a 1,500,000-frame claim over two frames of data was read";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bomb.bvh"), std::string::npos) << m;
    EXPECT_NE(m.find("1500000 frames"), std::string::npos) << m;
    EXPECT_NE(m.find("hold at most"), std::string::npos) << m;
  }
}

// A frame time under a millisecond is refused (no capture runs faster, and it lets a short file
// claim a second of millions of frames), and a bounded read (an upload) refuses more joint
// positions than it allows, whatever few values the joints carry.
TEST(Bvh, FrameTimesAndJointPositionsAreBounded) {
  std::string fast = kChain;
  fast.replace(fast.find("Frame Time:"), std::string("Frame Time: 0.033333").size(), "Frame Time: 0.0000001");
  expect_bvh_error(fast, "frame time must be in [0.001, 10]");
  // A root with channels and 1,000 zero-channel joints: 2 frames of 6 values hold 2,002 positions.
  std::string many =
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n";
  for (int j = 0; j < 1000; ++j) many += "  JOINT j" + std::to_string(j) + "\n  {\n    OFFSET 0 1 0\n  }\n";
  many += "}\nMOTION\n";
  std::string frames;
  for (int f = 0; f < 4000; ++f) frames += "0 0 0 0 0 0\n";
  const std::string file = many + "Frames: 4000\nFrame Time: 0.001\n" + frames;
  ASSERT_LT(file.size(), 100000u);
  EXPECT_EQ(parse_bvh(file, "many.bvh").joints.size(), 1001u);
  // 4,000 frames of 1,001 joints: 4,004,000 positions, over the bound of an upload (4 s at 20 fps
  // would pass the length bound); an unbounded read (the CLI's) takes it.
  try {
    parse_motion_file(file, "many.bvh", "bvh", SkeletonDef::builtin(), "bandai", 1000);
    FAIL() << "an upload of 4 million joint positions was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("4000 frames of 1001 joints"), std::string::npos) << e.what();
  }
}

TEST(Bvh, ReadsRealBandaiClip) {
  Bvh b = read_bvh(test::samples() + "/dataset-2_walk_normal_001.bvh");
  EXPECT_EQ(b.frames, 273);
  EXPECT_GE(b.find("Hand_L"), 0);
  EXPECT_NEAR(b.fps(), 30.0, 0.01);
}

}  // namespace
}  // namespace effort
