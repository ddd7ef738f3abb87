// The PNG writer and the trend plots: the file decodes (zlib, CRCs) to the pixels drawn.
#include <gtest/gtest.h>
#include <zlib.h>

#include "framework/core/canvas.h"
#include "framework/core/error.h"
#include "framework/eval/trend_plot.h"
#include "framework/motion/npy.h"
#include "tests/test_support.h"

namespace effort {
namespace {

uint32_t be32(const std::string& s, size_t at) {
  return (static_cast<uint32_t>(static_cast<uint8_t>(s[at])) << 24) | (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 1])) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 2])) << 8) | static_cast<uint32_t>(static_cast<uint8_t>(s[at + 3]));
}

/// Decodes an 8-bit RGB, unfiltered PNG as Canvas writes it, checking every chunk's CRC.
std::vector<uint8_t> decode(const std::string& png, int& w, int& h) {
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::string idat;
  size_t at = 8;
  while (at + 12 <= png.size()) {
    uint32_t len = be32(png, at);
    std::string type = png.substr(at + 4, 4), data = png.substr(at + 8, len);
    uint32_t crc = static_cast<uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(png.data() + at + 4), len + 4));
    EXPECT_EQ(crc, be32(png, at + 8 + len)) << type;
    if (type == "IHDR") {
      w = static_cast<int>(be32(data, 0));
      h = static_cast<int>(be32(data, 4));
      EXPECT_EQ(data[8], 8);
      EXPECT_EQ(data[9], 2);
    }
    if (type == "IDAT") idat += data;
    at += 12 + len;
  }
  EXPECT_EQ(at, png.size());
  std::vector<uint8_t> raw(static_cast<size_t>(h) * (static_cast<size_t>(w) * 3 + 1));
  uLongf n = static_cast<uLongf>(raw.size());
  EXPECT_EQ(uncompress(raw.data(), &n, reinterpret_cast<const Bytef*>(idat.data()), static_cast<uLong>(idat.size())), Z_OK);
  EXPECT_EQ(n, raw.size());
  return raw;
}

TEST(Canvas, PngDecodesToThePixelsDrawn) {
  Canvas c(20, 10);
  c.line(0, 5, 19, 5, {255, 0, 0});
  c.fill(2, 1, 4, 3, {0, 0, 255});
  c.set(100, 100, {0, 255, 0});  // clipped, not a crash
  int w = 0, h = 0;
  auto raw = decode(c.png(), w, h);
  ASSERT_EQ(w, 20);
  ASSERT_EQ(h, 10);
  auto px = [&](int x, int y) {
    size_t i = static_cast<size_t>(y) * (20 * 3 + 1) + 1 + static_cast<size_t>(x) * 3;
    return std::vector<int>{raw[i], raw[i + 1], raw[i + 2]};
  };
  EXPECT_EQ(raw[0], 0);  // filter byte
  EXPECT_EQ(px(7, 5), (std::vector<int>{255, 0, 0}));
  EXPECT_EQ(px(3, 2), (std::vector<int>{0, 0, 255}));
  EXPECT_EQ(px(3, 8), (std::vector<int>{255, 255, 255}));
  // Text draws ink inside its box only.
  Canvas t(40, 10);
  int width = t.text(1, 1, "0.7", {0, 0, 0});
  EXPECT_EQ(width, Canvas::text_width("0.7"));
  int ink = 0;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 40; ++x) ink += t.at(x, y).r == 0;
  EXPECT_GT(ink, 10);
  EXPECT_EQ(t.at(30, 5).r, 255);
  EXPECT_THROW(Canvas(0, 10), Error);
}

TEST(TrendPlot, OneFilePerPromptWithEveryRegionDrawn) {
  PromptConsistency p;
  p.prompt = {"a person waves both hands", "upper"};
  p.regions = {"root", "head"};
  for (double s : {0.7, 1.0, 1.3}) {
    EvalSample e;
    e.scale = s;
    e.effort.regions = {{"root", 0.05 * s, 3 * s}, {"head", 0.05, 3}};
    p.samples.push_back(e);
  }
  p.peak = p.collective = {Spearman{}, Spearman{}};
  Consistency c;
  c.prompts = {p};
  test::TempDir d;
  auto files = write_trend_plots(c, d / "trends");
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0], d / "trends/01-a-person-waves-both-hands.png");
  int w = 0, h = 0;
  decode(read_file(files[0]), w, h);
  EXPECT_EQ(w, 1000);
  // Both regions' colours appear in the plot.
  Canvas plot = trend_plot(p);
  bool blue = false, orange = false;
  for (int y = 0; y < plot.height(); ++y)
    for (int x = 0; x < 760; ++x) {
      Rgb q = plot.at(x, y);
      blue |= q.r == 31 && q.g == 119 && q.b == 180;
      orange |= q.r == 255 && q.g == 127 && q.b == 14;
    }
  EXPECT_TRUE(blue);
  EXPECT_TRUE(orange);
}

}  // namespace
}  // namespace effort
