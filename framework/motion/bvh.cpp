#include "framework/motion/bvh.h"

#include <cctype>
#include <cmath>
#include <cstdlib>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {

namespace {

constexpr int kMaxJoints = 1024;
constexpr long kMaxValues = 200L * 1000 * 1000;  // refuse files that would need > 1.6 GB

/// Whitespace tokenizer that remembers line numbers for error messages.
class Tokens {
 public:
  Tokens(const std::string& text, const std::string& name) : s_(text), name_(name) {}
  bool done() {
    skip();
    return pos_ >= s_.size();
  }
  std::string next(const char* expected) {
    skip();
    if (pos_ >= s_.size()) fail(std::string("unexpected end of file, expected ") + expected);
    size_t start = pos_;
    while (pos_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    return s_.substr(start, pos_ - start);
  }
  void expect(const std::string& word) {
    std::string t = next(("'" + word + "'").c_str());
    if (t != word) fail("expected '" + word + "', got '" + t + "'");
  }
  double number(const char* what) {
    std::string t = next(what);
    char* end = nullptr;
    double v = std::strtod(t.c_str(), &end);
    if (end != t.c_str() + t.size()) fail(std::string("expected a number (") + what + "), got '" + t + "'");
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite ('" + t + "')");
    return v;
  }
  /// Bytes not yet read.
  size_t remaining() const { return s_.size() - pos_; }
  [[noreturn]] void fail(const std::string& msg) const {
    throw Error(ErrorCode::kInvalidArgument, name_ + ":" + std::to_string(line()), "malformed BVH: " + msg);
  }
  int line() const {
    int l = 1;
    for (size_t i = 0; i < pos_ && i < s_.size(); ++i) l += s_[i] == '\n';
    return l;
  }
  // Fast path for the MOTION block: parses numbers without building strings.
  double fast_number(const char* what) {
    skip();
    if (pos_ >= s_.size()) fail(std::string("unexpected end of file, expected ") + what);
    const char* b = s_.c_str() + pos_;
    char* end = nullptr;
    double v = std::strtod(b, &end);
    if (end == b || (*end && !std::isspace(static_cast<unsigned char>(*end)))) {
      std::string t = next(what);
      fail(std::string("expected a number (") + what + "), got '" + t + "'");
    }
    pos_ += static_cast<size_t>(end - b);
    if (!std::isfinite(v)) fail(std::string(what) + " is not finite");
    return v;
  }

 private:
  void skip() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  const std::string& s_;
  std::string name_;
  size_t pos_ = 0;
};

BvhChannel parse_channel(Tokens& tk) {
  std::string c = tk.next("a channel name");
  std::string l;
  for (char ch : c) l += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (l == "xposition") return BvhChannel::kXpos;
  if (l == "yposition") return BvhChannel::kYpos;
  if (l == "zposition") return BvhChannel::kZpos;
  if (l == "xrotation") return BvhChannel::kXrot;
  if (l == "yrotation") return BvhChannel::kYrot;
  if (l == "zrotation") return BvhChannel::kZrot;
  tk.fail("unknown channel '" + c + "' (expected X/Y/Z position or rotation)");
}

void parse_joint(Tokens& tk, Bvh& bvh, int parent, const std::string& name, int& channel_count) {
  if (static_cast<int>(bvh.joints.size()) >= kMaxJoints) tk.fail("more than " + std::to_string(kMaxJoints) + " joints");
  int self = static_cast<int>(bvh.joints.size());
  BvhJoint j;
  j.name = name;
  j.parent = parent;
  bvh.joints.push_back(j);
  tk.expect("{");
  tk.expect("OFFSET");
  Vec3 off{tk.number("OFFSET x"), tk.number("OFFSET y"), tk.number("OFFSET z")};
  bvh.joints[self].offset = off;
  std::string t = tk.next("CHANNELS, JOINT, End or }");
  if (t == "CHANNELS") {
    double n = tk.number("channel count");
    if (n < 0 || n > 6 || n != std::floor(n)) tk.fail("channel count must be 0..6, got " + std::to_string(n));
    bvh.joints[self].first_channel = channel_count;
    for (int i = 0; i < static_cast<int>(n); ++i) bvh.joints[self].channels.push_back(parse_channel(tk));
    channel_count += static_cast<int>(n);
    t = tk.next("JOINT, End or }");
  }
  while (t != "}") {
    if (t == "JOINT") {
      std::string child = tk.next("a joint name");
      if (bvh.find(child) >= 0) tk.fail("duplicate joint name '" + child + "'");
      parse_joint(tk, bvh, self, child, channel_count);
    } else if (t == "End") {
      tk.expect("Site");
      tk.expect("{");
      tk.expect("OFFSET");
      BvhJoint e;
      e.name = name + "_End";
      e.parent = self;
      e.end_site = true;
      e.offset = {tk.number("OFFSET x"), tk.number("OFFSET y"), tk.number("OFFSET z")};
      e.first_channel = channel_count;
      tk.expect("}");
      bvh.joints.push_back(e);
    } else {
      tk.fail("expected JOINT, End Site or '}', got '" + t + "'");
    }
    t = tk.next("JOINT, End or }");
  }
}

}  // namespace

int Bvh::find(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<std::string> Bvh::names() const {
  std::vector<std::string> out;
  for (const auto& j : joints) out.push_back(j.name);
  return out;
}

Bvh parse_bvh(const std::string& text, const std::string& name) {
  Tokens tk(text, name);
  Bvh bvh;
  if (tk.done()) throw Error(ErrorCode::kInvalidArgument, name, "malformed BVH: the file is empty");
  tk.expect("HIERARCHY");
  tk.expect("ROOT");
  int channels = 0;
  parse_joint(tk, bvh, -1, tk.next("the root joint name"), channels);
  std::string t = tk.next("MOTION or another ROOT");
  if (t == "ROOT") tk.fail("files with several ROOT hierarchies are not supported");
  if (t != "MOTION") tk.fail("expected MOTION, got '" + t + "'");
  tk.expect("Frames:");
  double frames = tk.number("frame count");
  if (frames < 1 || frames != std::floor(frames) || frames > 1e7)
    tk.fail("frame count must be a positive integer, got " + std::to_string(frames));
  tk.expect("Frame");
  tk.expect("Time:");
  bvh.frame_time = tk.number("frame time");
  // 1000 fps is beyond any capture system's rate; a shorter frame time only lets a file claim
  // millions of frames that last a second.
  if (!(bvh.frame_time >= 0.001) || bvh.frame_time > 10)
    tk.fail("frame time must be in [0.001, 10] seconds, got " + std::to_string(bvh.frame_time));
  bvh.frames = static_cast<int>(frames);
  bvh.channels_per_frame = channels;
  long total = static_cast<long>(bvh.frames) * channels;
  if (total > kMaxValues) tk.fail("motion block too large (" + std::to_string(total) + " values)");
  // The header's count is a claim: a value takes at least a digit and a separator, so the bytes
  // that follow bound how many there can be, and the buffer is sized by what the file carries.
  const size_t most = (tk.remaining() + 1) / 2;
  if (static_cast<size_t>(total) > most)
    tk.fail("the header says " + std::to_string(bvh.frames) + " frames of " + std::to_string(channels) +
            " values, but the " + std::to_string(tk.remaining()) + " bytes after it hold at most " +
            std::to_string(most) + " values (" + std::to_string(channels > 0 ? most / channels : 0) + " frames)");
  bvh.values.resize(static_cast<size_t>(total));
  for (int f = 0; f < bvh.frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      if (tk.done())
        tk.fail("truncated motion data: frame " + std::to_string(f + 1) + " of " + std::to_string(bvh.frames) +
                " has " + std::to_string(c) + " of " + std::to_string(channels) + " values");
      bvh.values[static_cast<size_t>(f) * channels + c] = tk.fast_number("a channel value");
    }
  }
  if (!tk.done())
    tk.fail("unexpected data after the last frame (the Frames: count says " + std::to_string(bvh.frames) + ")");
  return bvh;
}

Bvh read_bvh(const std::string& path) { return parse_bvh(read_file(path), path); }

Joints Bvh::forward_kinematics() const {
  const int J = static_cast<int>(joints.size());
  Joints out(frames, J);
  std::vector<Quat> world_rot(J);
  const double deg = M_PI / 180.0;
  for (int f = 0; f < frames; ++f) {
    const double* v = values.data() + static_cast<size_t>(f) * channels_per_frame;
    for (int j = 0; j < J; ++j) {
      const BvhJoint& bj = joints[j];
      Vec3 trans = bj.offset;
      Quat local;
      for (size_t c = 0; c < bj.channels.size(); ++c) {
        double x = v[bj.first_channel + c];
        switch (bj.channels[c]) {
          case BvhChannel::kXpos:
            trans.x = x;
            break;
          case BvhChannel::kYpos:
            trans.y = x;
            break;
          case BvhChannel::kZpos:
            trans.z = x;
            break;
          case BvhChannel::kXrot:
            local = local * axis_angle({1, 0, 0}, x * deg);
            break;
          case BvhChannel::kYrot:
            local = local * axis_angle({0, 1, 0}, x * deg);
            break;
          case BvhChannel::kZrot:
            local = local * axis_angle({0, 0, 1}, x * deg);
            break;
        }
      }
      if (bj.parent < 0) {
        out.at(f, j) = trans;
        world_rot[j] = local;
      } else {
        out.at(f, j) = out.at(f, bj.parent) + rotate(world_rot[bj.parent], trans);
        world_rot[j] = world_rot[bj.parent] * local;
      }
    }
  }
  return out;
}

}  // namespace effort
