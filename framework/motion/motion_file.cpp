#include "framework/motion/motion_file.h"

#include <filesystem>
#include <fstream>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/motion/bvh.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/joints.h"
#include "framework/motion/retarget.h"
#include "framework/motion/speed_augment.h"

namespace fs = std::filesystem;

namespace effort {

MotionFile parse_motion_file(const std::string& bytes, const std::string& name, const std::string& format,
                             const SkeletonDef& sk, const std::string& preset, int max_frames) {
  MotionFile m;
  auto bound = [&](double frames) {
    if (max_frames > 0 && frames > max_frames + 1)
      throw Error(ErrorCode::kInvalidArgument, name,
                  std::to_string(static_cast<long>(frames)) + " frames at " + std::to_string(kEffortFps) +
                      " fps: more than the " + std::to_string(max_frames) + " allowed");
  };
  if (format == "bvh") {
    Bvh bvh = parse_bvh(bytes, name);
    bound((bvh.frames - 1) * bvh.frame_time * kEffortFps + 1);
    // Forward kinematics makes every joint's position in every frame: bounded where the caller
    // bounds the motion (an upload), however few values the file's joints carry.
    const double positions = static_cast<double>(bvh.frames) * static_cast<double>(bvh.joints.size());
    if (max_frames > 0 && positions > kMaxBvhPositions)
      throw Error(ErrorCode::kInvalidArgument, name,
                  std::to_string(bvh.frames) + " frames of " + std::to_string(bvh.joints.size()) +
                      " joints: more than the " + std::to_string(kMaxBvhPositions) + " joint positions allowed");
    m.features = hml::extract_features(resample(bvh_to_skeleton(bvh, preset, sk), bvh.fps(), kEffortFps), sk).features;
    m.kind = "bvh";
    return m;
  }
  if (format != "npy")
    throw Error(ErrorCode::kInvalidArgument, name,
                "a motion is a .npy (features T x 263 or joints T x " + std::to_string(sk.num_joints()) +
                    " x 3) or a .bvh file");
  NdArray a = parse_npy(bytes, name);
  if (!a.shape.empty()) bound(static_cast<double>(a.shape[0]));
  if (a.shape.size() == 2) {
    hml::check_features(a, name);
    m.features = std::move(a);
    m.kind = "features";
  } else if (a.shape.size() == 3) {
    m.features = hml::extract_features(joints_from_array(a, name, sk.num_joints()), sk).features;
    m.kind = "joints";
  } else {
    throw Error(ErrorCode::kInvalidArgument, name,
                "shape " + a.shape_str() + ": expected features (T, 263) or joints (T, " +
                    std::to_string(sk.num_joints()) + ", 3)");
  }
  return m;
}

MotionFile read_motion_file(const std::string& path, const SkeletonDef& sk, const std::string& preset) {
  if (!fs::exists(path)) throw Error(ErrorCode::kNotFound, path, "no such motion file");
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty()) ext = ext.substr(1);
  if (ext != "bvh" && ext != "npy")
    throw Error(ErrorCode::kInvalidArgument, path,
                "a motion is a .npy (features T x 263 or joints T x " + std::to_string(sk.num_joints()) +
                    " x 3) or a .bvh file");
  MotionFile m = parse_motion_file(read_file(path), path, ext, sk, preset);
  if (ext == "bvh") return m;
  const fs::path p(path);
  if (p.parent_path().filename() == "new_joint_vecs" || p.parent_path().filename() == "new_joints") {
    std::ifstream text(p.parent_path().parent_path() / "texts" / (p.stem().string() + ".txt"));
    std::string line;
    if (std::getline(text, line) && !line.empty()) m.caption = line.substr(0, line.find('#'));
  }
  return m;
}

}  // namespace effort
