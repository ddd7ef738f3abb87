// BVH and GIF export: the BVH reads back through our parser to the same positions; the GIF is
// decoded by an independent reader (Debian's python3-pil) and, frame by frame, by giflib.
#include <gtest/gtest.h>

#include <gif_lib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "framework/core/error.h"
#include "framework/motion/bvh.h"
#include "framework/motion/bvh_export.h"
#include "framework/motion/gif_render.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/retarget.h"
#include "framework/motion/speed_augment.h"
#include "tests/test_support.h"

namespace effort {
namespace {

const SkeletonDef& sk() { return SkeletonDef::builtin(); }

Joints kick() {
  Bvh b = read_bvh(test::samples() + "/dataset-1_kick_normal_001.bvh");
  Joints j = resample(bvh_to_skeleton(b, "bandai", sk()), b.fps(), 20);
  return hml::recover_from_ric(hml::extract_features(j, sk()).features);
}

TEST(BvhExport, ReadsBackToTheSamePositions) {
  Joints j = kick();
  Bvh b = parse_bvh(bvh_from_joints(j, sk()), "export.bvh");
  EXPECT_EQ(b.frames, j.frames);
  EXPECT_NEAR(b.fps(), 20, 1e-9);
  Joints w = b.forward_kinematics();
  double worst = 0;
  for (int k = 0; k < 22; ++k) {
    int bi = b.find(sk().joints[k]);
    ASSERT_GE(bi, 0) << sk().joints[k];
    for (int t = 0; t < j.frames; ++t) worst = std::max(worst, norm(w.at(t, bi) * 0.01 - j.at(t, k)));
  }
  EXPECT_LT(worst, 1e-5);
  // The rest offsets are the reference skeleton's bones, in centimetres.
  EXPECT_NEAR(b.joints[b.find("l_knee")].offset.y, -39.3623, 1e-3);
}

TEST(BvhExport, RefusesBadInput) {
  Joints j(5, 21);
  EXPECT_THROW(bvh_from_joints(j, sk()), Error);
  Joints n(5, 22);
  n.at(2, 3).x = std::nan("");
  EXPECT_THROW(bvh_from_joints(n, sk()), Error);
}

TEST(GifExport, DecodesWithAnIndependentReader) {
  test::TempDir d;
  Joints j = kick().slice(0, 40);
  write_gif(d / "k.gif", j, sk());
  std::string out;
  std::string cmd =
      "/usr/bin/python3 -c \"from PIL import Image; im = Image.open('" + (d / "k.gif") +
      "'); print(im.n_frames, im.size[0], im.size[1]); im.seek(10); c = im.convert('RGB').getcolors(1000); "
      "print(sorted(x[1] for x in c))\"";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << out;
  EXPECT_NE(out.find("40 256 256"), std::string::npos) << out;
  EXPECT_NE(out.find("(210, 40, 40)"), std::string::npos) << out;  // left limbs
  EXPECT_NE(out.find("(40, 80, 210)"), std::string::npos) << out;  // right limbs
  EXPECT_THROW(render_gif(Joints(3, 21), sk()), Error);
}

int read_memory(GifFileType* gif, GifByteType* out, int n) {
  auto* src = static_cast<std::pair<const std::string*, size_t>*>(gif->UserData);
  const int k = static_cast<int>(std::min<size_t>(static_cast<size_t>(n), src->first->size() - src->second));
  std::memcpy(out, src->first->data() + src->second, static_cast<size_t>(k));
  src->second += static_cast<size_t>(k);
  return k;
}

TEST(GifExport, EveryFrameDecodesWithGiflibToTheFigureDrawn) {
  // A whole clip at 256 x 256 pixels (LZW dictionary resets within a frame); each frame a full image.
  Joints j = kick();
  ASSERT_GE(j.frames, 40);
  GifOptions o;
  o.fps = 20;
  const std::string bytes = render_gif(j, sk(), o);
  EXPECT_EQ(bytes.substr(0, 6), "GIF89a");
  std::pair<const std::string*, size_t> src{&bytes, 0};
  int err = 0;
  GifFileType* gif = DGifOpen(&src, read_memory, &err);
  ASSERT_NE(gif, nullptr) << GifErrorString(err);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK) << GifErrorString(gif->Error);
  EXPECT_EQ(gif->SWidth, 256);
  EXPECT_EQ(gif->SHeight, 256);
  ASSERT_EQ(gif->ImageCount, j.frames);
  ASSERT_NE(gif->SColorMap, nullptr);
  const GifColorType red = gif->SColorMap->Colors[2], blue = gif->SColorMap->Colors[3];
  EXPECT_EQ((std::vector<int>{red.Red, red.Green, red.Blue}), (std::vector<int>{210, 40, 40}));
  EXPECT_EQ((std::vector<int>{blue.Red, blue.Green, blue.Blue}), (std::vector<int>{40, 80, 210}));
  // giflib files the extensions before the first image with that image.
  bool loops = false;
  const SavedImage& first = gif->SavedImages[0];
  for (int e = 0; e < first.ExtensionBlockCount; ++e)
    loops = loops || (first.ExtensionBlocks[e].Function == APPLICATION_EXT_FUNC_CODE &&
                      first.ExtensionBlocks[e].ByteCount == 11 &&
                      std::memcmp(first.ExtensionBlocks[e].Bytes, "NETSCAPE2.0", 11) == 0);
  EXPECT_TRUE(loops) << "the animation must loop";
  for (int t = 0; t < gif->ImageCount; t += 37) {
    GraphicsControlBlock gcb;
    ASSERT_EQ(DGifSavedExtensionToGCB(gif, t, &gcb), GIF_OK);
    EXPECT_EQ(gcb.DelayTime, 5) << t;  // 20 fps = 5 centiseconds
    // Both sides of the figure are drawn in every frame, on a white background.
    const SavedImage& im = gif->SavedImages[t];
    ASSERT_EQ(im.ImageDesc.Width * im.ImageDesc.Height, 256 * 256);
    std::vector<int> count(8, 0);
    for (int k = 0; k < 256 * 256; ++k) ++count[im.RasterBits[k] & 7];
    EXPECT_GT(count[2], 20) << "left limbs in frame " << t;
    EXPECT_GT(count[3], 20) << "right limbs in frame " << t;
    EXPECT_GT(count[0], 256 * 256 / 2) << t;
  }
  DGifCloseFile(gif, &err);
}

TEST(GifExport, SideBySideDrawsBothMotionsAndHoldsTheShortersLastFrame) {
  const Joints j = kick();
  const std::string bytes = render_side_by_side(j.slice(0, 40), j.slice(0, 20), sk());
  std::pair<const std::string*, size_t> src{&bytes, 0};
  int err = 0;
  GifFileType* gif = DGifOpen(&src, read_memory, &err);
  ASSERT_NE(gif, nullptr) << GifErrorString(err);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK) << GifErrorString(gif->Error);
  ASSERT_EQ(gif->ImageCount, 40);
  const int n = gif->SWidth;
  // Left limbs (red) in the left and the right half of the picture: two figures.
  auto red_in = [&](int t, int x0, int x1) {
    int c = 0;
    for (int y = 0; y < n; ++y)
      for (int x = x0; x < x1; ++x) c += (gif->SavedImages[t].RasterBits[y * n + x] & 7) == 2;
    return c;
  };
  for (int t : {0, 30}) {
    EXPECT_GT(red_in(t, 0, n / 2), 20) << t;
    EXPECT_GT(red_in(t, n / 2, n), 20) << t;
  }
  // The right one has 20 frames: from then on its half stays as it was at its last frame.
  auto half = [&](int t) {
    std::vector<uint8_t> h;
    for (int y = 0; y < n; ++y)
      for (int x = n / 2 + 20; x < n; ++x) h.push_back(gif->SavedImages[t].RasterBits[y * n + x]);
    return h;
  };
  EXPECT_EQ(half(25), half(39));
  EXPECT_NE(half(5), half(15));
  DGifCloseFile(gif, &err);
  EXPECT_THROW(render_side_by_side(j, Joints(3, 21), sk()), Error);
}

}  // namespace
}  // namespace effort
