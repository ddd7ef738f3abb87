#include "framework/motion/gif_render.h"

#include <gif_lib.h>

#include <algorithm>
#include <cmath>

#include "framework/core/error.h"
#include "framework/motion/npy.h"

namespace effort {

namespace {

enum Colour : uint8_t { kWhite = 0, kBlack = 1, kRed = 2, kBlue = 3, kGrey = 4 };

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

/// giflib's encoder writing into memory: a GIF89a of n x n frames over the palette above, looping
/// forever (the NETSCAPE2.0 extension), each frame a full image with its delay.
class GifWriter {
 public:
  explicit GifWriter(int n) : n_(n) {
    int err = 0;
    gif_ = EGifOpen(&out_, &GifWriter::append, &err);
    if (!gif_) fail("cannot start the encoder", err);
    try {
      header(n);
    } catch (...) {
      EGifCloseFile(gif_, nullptr);  // the destructor of a half-built object does not run
      throw;
    }
  }
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;
  ~GifWriter() {
    if (gif_) EGifCloseFile(gif_, nullptr);
  }

  void frame(std::vector<uint8_t>& pixels, int delay_centiseconds) {
    GraphicsControlBlock gcb{};
    gcb.DisposalMode = DISPOSE_DO_NOT;
    gcb.DelayTime = delay_centiseconds;
    gcb.TransparentColor = NO_TRANSPARENT_COLOR;
    GifByteType ext[4];
    const size_t len = EGifGCBToExtension(&gcb, ext);
    check(EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(len), ext), "frame delay");
    check(EGifPutImageDesc(gif_, 0, 0, n_, n_, false, nullptr), "image descriptor");
    for (int y = 0; y < n_; ++y) check(EGifPutLine(gif_, pixels.data() + static_cast<size_t>(y) * n_, n_), "image row");
  }
  std::string finish() {
    int err = 0;
    const int ok = EGifCloseFile(gif_, &err);
    gif_ = nullptr;
    if (ok != GIF_OK) fail("cannot finish the file", err);
    return std::move(out_);
  }

 private:
  void header(int n) {
    EGifSetGifVersion(gif_, true);
    const GifColorType palette[8] = {{255, 255, 255}, {30, 30, 30}, {210, 40, 40}, {40, 80, 210},
                                     {170, 170, 170}, {0, 0, 0},    {0, 0, 0},     {0, 0, 0}};
    ColorMapObject* map = GifMakeMapObject(8, palette);
    const int ok = map ? EGifPutScreenDesc(gif_, n, n, 8, kWhite, map) : GIF_ERROR;
    GifFreeMapObject(map);
    check(ok, "screen descriptor");
    static const GifByteType kNetscape[] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
    static const GifByteType kLoopForever[] = {1, 0, 0};
    check(EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE), "loop extension");
    check(EGifPutExtensionBlock(gif_, sizeof kNetscape, kNetscape), "loop extension");
    check(EGifPutExtensionBlock(gif_, sizeof kLoopForever, kLoopForever), "loop extension");
    check(EGifPutExtensionTrailer(gif_), "loop extension");
  }
  static int append(GifFileType* gif, const GifByteType* bytes, int len) {
    static_cast<std::string*>(gif->UserData)->append(reinterpret_cast<const char*>(bytes), static_cast<size_t>(len));
    return len;
  }
  void check(int ok, const char* what) {
    if (ok != GIF_OK) fail(std::string("cannot write the ") + what, gif_->Error);
  }
  [[noreturn]] static void fail(const std::string& what, int err) {
    const char* why = GifErrorString(err);
    throw Error(ErrorCode::kInternal, "GIF", what + " (giflib: " + (why ? why : "unknown error") + ")");
  }
  int n_;
  std::string out_;
  GifFileType* gif_ = nullptr;
};

}  // namespace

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
  GifWriter gif(n);
  const int delay = static_cast<int>(std::lround(100.0 / o.fps));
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
    for (int j = 0; j < jt.joints; ++j) {
      if (sk.parents[j] < 0) continue;  // a root (two of them side by side)
      auto a = px(jt.at(t, sk.parents[j])), b = px(jt.at(t, j));
      draw_line(img, n, a.first, a.second, b.first, b.second, side(j), std::max(2, n / 96));
    }
    gif.frame(img, delay);
  }
  return gif.finish();
}

std::string render_side_by_side(const Joints& left, const Joints& right, const SkeletonDef& sk, const GifOptions& o,
                                double gap_m) {
  const int J = sk.num_joints();
  if (left.joints != J || right.joints != J) throw Error("GIF: expected " + std::to_string(J) + " joints");
  if (left.frames < 1 || right.frames < 1) throw Error("GIF: no frames");
  // One figure of both skeletons: the second's joints follow the first's, shifted across the view.
  SkeletonDef both = sk;
  both.joints.insert(both.joints.end(), sk.joints.begin(), sk.joints.end());
  for (int j = 0; j < J; ++j) both.parents.push_back(sk.parents[j] < 0 ? -1 : sk.parents[j] + J);
  const double yaw = o.yaw_degrees * M_PI / 180;
  const Vec3 shift{gap_m * std::cos(yaw), 0, -gap_m * std::sin(yaw)};
  const int frames = std::max(left.frames, right.frames);
  Joints j(frames, 2 * J);
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < J; ++k) {
      j.at(t, k) = left.at(std::min(t, left.frames - 1), k);
      const Vec3& r = right.at(std::min(t, right.frames - 1), k);
      j.at(t, J + k) = Vec3{r.x + shift.x, r.y + shift.y, r.z + shift.z};
    }
  return render_gif(j, both, o);
}

void write_gif(const std::string& path, const Joints& joints, const SkeletonDef& skeleton, const GifOptions& options) {
  write_file_atomic(path, render_gif(joints, skeleton, options));
}

}  // namespace effort
