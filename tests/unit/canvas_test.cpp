// The PNG writer and the trend plots: the file decodes (libpng: CRCs, zlib) to the pixels drawn.
#include <gtest/gtest.h>
#include <png.h>

#include "framework/core/canvas.h"
#include "framework/core/error.h"
#include "framework/eval/trend_plot.h"
#include "framework/motion/npy.h"
#include "tests/test_support.h"

namespace effort {
namespace {

/// Decodes a PNG with libpng (signature, every chunk's CRC and the zlib stream checked) to RGB rows.
std::vector<uint8_t> decode(const std::string& png, int& w, int& h) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  EXPECT_TRUE(png_image_begin_read_from_memory(&image, png.data(), png.size())) << image.message;
  EXPECT_EQ(image.format & PNG_FORMAT_FLAG_COLOR, PNG_FORMAT_FLAG_COLOR);  // written as colour, not palette or grey
  image.format = PNG_FORMAT_RGB;
  w = static_cast<int>(image.width);
  h = static_cast<int>(image.height);
  std::vector<uint8_t> rgb(PNG_IMAGE_SIZE(image));
  EXPECT_TRUE(png_image_finish_read(&image, nullptr, rgb.data(), 0, nullptr)) << image.message;
  return rgb;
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
    size_t i = (static_cast<size_t>(y) * 20 + static_cast<size_t>(x)) * 3;
    return std::vector<int>{raw[i], raw[i + 1], raw[i + 2]};
  };
  // A corrupted file is refused by the decoder (the CRCs are checked).
  std::string broken = c.png();
  broken[broken.size() / 2] ^= 0x5a;
  png_image bad{};
  bad.version = PNG_IMAGE_VERSION;
  std::vector<uint8_t> sink(20 * 10 * 3);
  const bool read = png_image_begin_read_from_memory(&bad, broken.data(), broken.size()) &&
                    (bad.format = PNG_FORMAT_RGB, png_image_finish_read(&bad, nullptr, sink.data(), 0, nullptr));
  EXPECT_FALSE(read);
  png_image_free(&bad);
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
