#pragma once
// An RGB raster with lines, rectangles and a built-in 5x7 pixel font, written out as PNG by
// libpng: the project's plots (trend plots of `effort eval`).
#include <cstdint>
#include <string>
#include <vector>

namespace effort {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

/// A width x height image, white to start with; coordinates outside it are clipped.
class Canvas {
 public:
  Canvas(int width, int height, Rgb background = {255, 255, 255});
  int width() const { return w_; }
  int height() const { return h_; }
  void set(int x, int y, Rgb c);
  Rgb at(int x, int y) const;
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1);
  void fill(int x0, int y0, int x1, int y1, Rgb c);
  /// Text with its top-left corner at (x, y), `scale` pixels per font pixel; characters the
  /// font lacks are drawn as a box. Returns the width drawn.
  int text(int x, int y, const std::string& s, Rgb c, int scale = 1);
  static int text_width(const std::string& s, int scale = 1);
  /// The image as a PNG file's bytes (8-bit RGB).
  std::string png() const;

 private:
  int w_, h_;
  std::vector<uint8_t> px_;  // RGB rows
};

/// Writes `canvas.png()` to `path` atomically.
void write_png(const std::string& path, const Canvas& canvas);

}  // namespace effort
