// BVH and GIF export: the BVH reads back through our parser to the same positions; the GIF is
// decoded by an independent reader (Debian's python3-pil).
#include <gtest/gtest.h>

#include <cstdio>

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
  std::string cmd = "/usr/bin/python3 -c \"from PIL import Image; im = Image.open('" + (d / "k.gif") +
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

// A plain GIF LZW decoder, written from the format's description, to check the encoder.
std::vector<uint8_t> lzw_decode(const std::string& data, int min_code) {
  const int clear = 1 << min_code, end = clear + 1;
  std::vector<std::vector<uint8_t>> dict;
  auto reset = [&] {
    dict.clear();
    for (int i = 0; i < clear + 2; ++i) dict.push_back({static_cast<uint8_t>(i)});
  };
  reset();
  int width = min_code + 1;
  size_t bitpos = 0;
  auto read = [&]() {
    int code = 0;
    for (int b = 0; b < width; ++b, ++bitpos)
      if (static_cast<unsigned char>(data[bitpos / 8]) >> (bitpos % 8) & 1) code |= 1 << b;
    return code;
  };
  std::vector<uint8_t> out;
  int prev = -1;
  while ((bitpos + width) <= data.size() * 8) {
    int code = read();
    if (code == clear) { reset(); width = min_code + 1; prev = -1; continue; }
    if (code == end) break;
    std::vector<uint8_t> entry;
    if (code < static_cast<int>(dict.size())) entry = dict[code];
    else { entry = dict[prev]; entry.push_back(dict[prev][0]); }
    out.insert(out.end(), entry.begin(), entry.end());
    if (prev >= 0 && dict.size() < 4096) {
      auto e = dict[prev];
      e.push_back(entry[0]);
      dict.push_back(e);
      if (dict.size() == (1u << width) && width < 12) ++width;
    }
    prev = code;
  }
  return out;
}

TEST(GifExport, LzwRoundTripsThroughADecoder) {
  // 70,000 pixels force dictionary resets; an empty image is still a valid stream.
  std::vector<uint8_t> px(70000);
  for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<uint8_t>((i * 7 + i / 13) % 5);
  EXPECT_EQ(lzw_decode(gif_lzw(px, 3), 3), px);
  std::vector<uint8_t> flat(5000, 2);
  EXPECT_EQ(lzw_decode(gif_lzw(flat, 3), 3), flat);
  EXPECT_TRUE(lzw_decode(gif_lzw({}, 3), 3).empty());
}

}  // namespace
}  // namespace effort
