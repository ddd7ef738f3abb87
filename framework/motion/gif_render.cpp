#include "framework/motion/gif_render.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "framework/core/error.h"
#include "framework/motion/npy.h"

namespace effort {

namespace {

enum Colour : uint8_t { kWhite = 0, kBlack = 1, kRed = 2, kBlue = 3, kGrey = 4 };

class BitWriter {
 public:
  void put(uint32_t code, int bits) {
    acc_ |= code << nbits_;
    nbits_ += bits;
    while (nbits_ >= 8) {
      out_ += static_cast<char>(acc_ & 0xff);
      acc_ >>= 8;
      nbits_ -= 8;
    }
  }
  std::string finish() {
    if (nbits_ > 0) out_ += static_cast<char>(acc_ & 0xff);
    return out_;
  }

 private:
  std::string out_;
  uint32_t acc_ = 0;
  int nbits_ = 0;
};

void draw_line(std::vector<uint8_t>& img, int size, double x0, double y0, double x1, double y1, uint8_t c, int thick) {
  int steps = static_cast<int>(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0))) + 1;
  for (int s = 0; s <= steps; ++s) {
    double f = static_cast<double>(s) / steps;
    int x = static_cast<int>(std::lround(x0 + (x1 - x0) * f)), y = static_cast<int>(std::lround(y0 + (y1 - y0) * f));
    for (int dy = -thick / 2; dy <= thick / 2; ++dy)
      for (int dx = -thick / 2; dx <= thick / 2; ++dx) {
        int px = x + dx, py = y + dy;
        if (px >= 0 && py >= 0 && px < size && py < size) img[static_cast<size_t>(py) * size + px] = c;
      }
  }
}

}  // namespace

std::string gif_lzw(const std::vector<uint8_t>& pixels, int min_code_size) {
  const uint32_t clear = 1u << min_code_size, end = clear + 1;
  BitWriter bw;
  std::map<std::pair<uint32_t, uint8_t>, uint32_t> dict;
  uint32_t next = end + 1;
  int width = min_code_size + 1;
  bw.put(clear, width);
  if (pixels.empty()) {
    bw.put(end, width);
    return bw.finish();
  }
  uint32_t prefix = pixels[0];
  for (size_t i = 1; i < pixels.size(); ++i) {
    uint8_t k = pixels[i];
    auto it = dict.find({prefix, k});
    if (it != dict.end()) {
      prefix = it->second;
      continue;
    }
    bw.put(prefix, width);
    if (next < 4096) {
      dict[{prefix, k}] = next++;
      if (next > (1u << width) && width < 12) ++width;
    } else {
      bw.put(clear, width);
      dict.clear();
      next = end + 1;
      width = min_code_size + 1;
    }
    prefix = k;
  }
  bw.put(prefix, width);
  bw.put(end, width);
  return bw.finish();
}

std::string render_gif(const Joints& jt, const SkeletonDef& sk, const GifOptions& o) {
  if (jt.joints != sk.num_joints()) throw Error("GIF: expected " + std::to_string(sk.num_joints()) + " joints");
  if (jt.frames < 1) throw Error("GIF: no frames");
  if (o.size < 32 || o.size > 2048) throw Error("GIF: size must be in [32, 2048]");
  const double yaw = o.yaw_degrees * M_PI / 180;
  auto project = [&](const Vec3& p) { return Vec3{p.x * std::cos(yaw) - p.z * std::sin(yaw), p.y, 0}; };
  double minx = 1e9, maxx = -1e9, miny = 1e9, maxy = -1e9;
  for (const auto& p : jt.p) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) throw Error("GIF: positions must be finite");
    Vec3 q = project(p);
    minx = std::min(minx, q.x), maxx = std::max(maxx, q.x), miny = std::min(miny, q.y), maxy = std::max(maxy, q.y);
  }
  miny = std::min(miny, 0.0);
  double span = std::max({maxx - minx, maxy - miny, 0.5}) * 1.1;
  double cx = (minx + maxx) / 2, cy = (miny + maxy) / 2;
  const int n = o.size;
  auto px = [&](const Vec3& p) {
    Vec3 q = project(p);
    return std::pair<double, double>{(q.x - cx) / span * n + n / 2.0, n / 2.0 - (q.y - cy) / span * n};
  };
  std::string out = "GIF89a";
  auto u16 = [&](int v) { out += static_cast<char>(v & 0xff); out += static_cast<char>((v >> 8) & 0xff); };
  u16(n);
  u16(n);
  out += static_cast<char>(0xF2);  // global colour table, 8 entries
  out += '\0';
  out += '\0';
  const uint8_t palette[8][3] = {{255, 255, 255}, {30, 30, 30}, {210, 40, 40}, {40, 80, 210}, {170, 170, 170}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (const auto& c : palette) out.append(reinterpret_cast<const char*>(c), 3);
  out += std::string("\x21\xFF\x0BNETSCAPE2.0\x03\x01\x00\x00\x00", 19);  // loop forever
  int delay = static_cast<int>(std::lround(100.0 / o.fps));
  std::vector<uint8_t> img(static_cast<size_t>(n) * n);
  auto side = [&](int j) {
    const std::string& name = sk.joints[j];
    if (name.rfind("l_", 0) == 0) return kRed;
    if (name.rfind("r_", 0) == 0) return kBlue;
    return kBlack;
  };
  for (int t = 0; t < jt.frames; ++t) {
    std::fill(img.begin(), img.end(), kWhite);
    const double floor_y = n / 2.0 + cy / span * n;
    draw_line(img, n, 0, floor_y, n - 1, floor_y, kGrey, 1);
    for (int j = 1; j < jt.joints; ++j) {
      auto a = px(jt.at(t, sk.parents[j])), b = px(jt.at(t, j));
      draw_line(img, n, a.first, a.second, b.first, b.second, side(j), std::max(2, n / 96));
    }
    out += std::string("\x21\xF9\x04\x04", 4);
    u16(delay);
    out += '\0';
    out += '\0';
    out += ',';
    u16(0);
    u16(0);
    u16(n);
    u16(n);
    out += '\0';
    const int min_code = 3;
    out += static_cast<char>(min_code);
    std::string data = gif_lzw(img, min_code);
    for (size_t i = 0; i < data.size(); i += 255) {
      size_t len = std::min<size_t>(255, data.size() - i);
      out += static_cast<char>(len);
      out.append(data, i, len);
    }
    out += '\0';
  }
  out += ';';
  return out;
}

void write_gif(const std::string& path, const Joints& joints, const SkeletonDef& skeleton, const GifOptions& options) {
  write_file_atomic(path, render_gif(joints, skeleton, options));
}

}  // namespace effort
