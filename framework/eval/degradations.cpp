#include "framework/eval/degradations.h"

#include <algorithm>
#include <numeric>

#include "framework/core/error.h"
#include "framework/core/strings.h"
#include "framework/motion/speed_augment.h"

namespace effort {

Joints add_joint_noise(const Joints& j, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, sigma);
  Joints out = j;
  for (auto& p : out.p) p += Vec3{n(rng), n(rng), n(rng)};
  return out;
}

namespace {

/// `count` distinct frames of 1 .. frames-1 (frame 0 is the motion's start), in order.
std::vector<int> pick_frames(int frames, int count, std::mt19937_64& rng) {
  std::vector<int> all(static_cast<size_t>(std::max(0, frames - 1)));
  std::iota(all.begin(), all.end(), 1);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(static_cast<size_t>(std::clamp(count, 0, static_cast<int>(all.size()))));
  std::sort(all.begin(), all.end());
  return all;
}

Joints frames_of(const Joints& j, const std::vector<int>& order) {
  Joints out(static_cast<int>(order.size()), j.joints);
  for (size_t t = 0; t < order.size(); ++t)
    for (int q = 0; q < j.joints; ++q) out.at(static_cast<int>(t), q) = j.at(order[t], q);
  return out;
}

}  // namespace

Joints drop_frames(const Joints& j, double share, std::mt19937_64& rng) {
  const auto gone = pick_frames(j.frames, static_cast<int>(share * j.frames + 0.5), rng);
  std::vector<int> kept;
  for (int t = 0; t < j.frames; ++t)
    if (!std::binary_search(gone.begin(), gone.end(), t)) kept.push_back(t);
  return frames_of(j, kept);
}

Joints duplicate_frames(const Joints& j, double share, std::mt19937_64& rng) {
  const auto twice = pick_frames(j.frames, static_cast<int>(share * j.frames + 0.5), rng);
  std::vector<int> order;
  for (int t = 0; t < j.frames && static_cast<int>(order.size()) < j.frames; ++t) {
    order.push_back(t);
    if (std::binary_search(twice.begin(), twice.end(), t) && static_cast<int>(order.size()) < j.frames)
      order.push_back(t);
  }
  return frames_of(j, order);
}

Joints reverse_time(const Joints& j) {
  std::vector<int> order(static_cast<size_t>(j.frames));
  for (int t = 0; t < j.frames; ++t) order[static_cast<size_t>(t)] = j.frames - 1 - t;
  return frames_of(j, order);
}

Joints freeze_joints(const Joints& j, const std::vector<int>& joints, int anchor) {
  Joints out = j;
  if (j.frames == 0) return out;
  for (int t = 0; t < j.frames; ++t) {
    if (anchor < 0) {
      for (int q = 0; q < j.joints; ++q) out.at(t, q) = j.at(0, q);
      continue;
    }
    for (int q : joints) out.at(t, q) = j.at(t, anchor) + (j.at(0, q) - j.at(0, anchor));
  }
  return out;
}

Joints change_speed(const Joints& j, double speed) {
  if (!(speed > 0)) throw Error(ErrorCode::kInvalidArgument, "speed", "must be positive, got " + fixed(speed, 3));
  return resample(j, 20.0, 20.0 / speed);
}

Joints glide(const Joints& j, double metres_per_frame) {
  Joints out = j;
  for (int t = 0; t < j.frames; ++t)
    for (int q = 0; q < j.joints; ++q) out.at(t, q) += Vec3{metres_per_frame * t, 0, 0};
  return out;
}

Joints mirror(const Joints& j, const SkeletonDef& sk) {
  if (j.joints != sk.num_joints())
    throw Error("mirror: a " + std::to_string(j.joints) + "-joint motion for a " + std::to_string(sk.num_joints()) +
                "-joint skeleton");
  std::vector<int> twin(static_cast<size_t>(sk.num_joints()));
  for (int q = 0; q < sk.num_joints(); ++q) {
    const std::string& n = sk.joints[static_cast<size_t>(q)];
    twin[static_cast<size_t>(q)] = q;
    if (n.rfind("l_", 0) == 0) twin[static_cast<size_t>(q)] = sk.index("r_" + n.substr(2));
    if (n.rfind("r_", 0) == 0) twin[static_cast<size_t>(q)] = sk.index("l_" + n.substr(2));
  }
  Joints out(j.frames, j.joints);
  for (int t = 0; t < j.frames; ++t)
    for (int q = 0; q < j.joints; ++q) {
      Vec3 p = j.at(t, twin[static_cast<size_t>(q)]);
      p.x = -p.x;
      out.at(t, q) = p;
    }
  return out;
}

std::vector<JointDegradation> calibration_ladder(const SkeletonDef& sk) {
  std::vector<JointDegradation> l;
  int rank = 0;
  for (double cm : {0.5, 1.0, 2.0, 5.0})
    l.push_back({"noise", fixed(cm, 1) + " cm", ++rank,
                 [cm](const Joints& j, std::mt19937_64& rng) { return add_joint_noise(j, cm / 100, rng); }});
  rank = 0;
  for (double share : {0.1, 0.25, 0.5})
    l.push_back({"dropped frames", fixed(100 * share, 0) + " %", ++rank,
                 [share](const Joints& j, std::mt19937_64& rng) { return drop_frames(j, share, rng); }});
  rank = 0;
  for (double share : {0.1, 0.25, 0.5})
    l.push_back({"duplicated frames", fixed(100 * share, 0) + " %", ++rank,
                 [share](const Joints& j, std::mt19937_64& rng) { return duplicate_frames(j, share, rng); }});
  l.push_back({"time reversed", "reversed", 1, [](const Joints& j, std::mt19937_64&) { return reverse_time(j); }});
  const int spine = sk.index("spine3");
  std::vector<int> left, both;
  for (const char* n : {"l_collar", "l_shoulder", "l_elbow", "l_wrist"}) left.push_back(sk.index(n));
  both = left;
  for (const char* n : {"r_collar", "r_shoulder", "r_elbow", "r_wrist"}) both.push_back(sk.index(n));
  l.push_back({"frozen", "left arm", 1,
               [left, spine](const Joints& j, std::mt19937_64&) { return freeze_joints(j, left, spine); }});
  l.push_back({"frozen", "both arms", 2,
               [both, spine](const Joints& j, std::mt19937_64&) { return freeze_joints(j, both, spine); }});
  l.push_back({"frozen", "whole body (first frame)", 3,
               [](const Joints& j, std::mt19937_64&) { return freeze_joints(j, {}, -1); }});
  rank = 0;
  for (double s : {0.85, 0.7})
    l.push_back(
        {"slower", "x" + fixed(s, 2), ++rank, [s](const Joints& j, std::mt19937_64&) { return change_speed(j, s); }});
  rank = 0;
  for (double s : {1.15, 1.3})
    l.push_back(
        {"faster", "x" + fixed(s, 2), ++rank, [s](const Joints& j, std::mt19937_64&) { return change_speed(j, s); }});
  l.push_back({"mirrored", "left-right", 1, [sk](const Joints& j, std::mt19937_64&) { return mirror(j, sk); }});
  rank = 0;
  for (double cm : {0.5, 1.0, 2.0})
    l.push_back({"sliding feet", fixed(cm, 1) + " cm a frame", ++rank,
                 [cm](const Joints& j, std::mt19937_64&) { return glide(j, cm / 100); }});
  return l;
}

}  // namespace effort
