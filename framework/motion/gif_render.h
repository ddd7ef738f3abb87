#pragma once
// Renders joint positions as an animated stick-figure GIF (GIF89a, looping, encoded by giflib): a
// 3/4 view, left limbs red, right limbs blue, the floor grey.
#include <string>

#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

struct GifOptions {
  int size = 256;  // pixels, square
  double fps = 20;
  double yaw_degrees = 35;  // view rotation about the vertical axis
};

std::string render_gif(const Joints& joints, const SkeletonDef& skeleton, const GifOptions& options = {});
/// `left` and `right` (the same skeleton) in one picture, side by side `gap_m` metres apart across
/// the view, on one scale and one floor, frame by frame (the shorter one holds its last frame):
/// a motion beside its edit.
std::string render_side_by_side(const Joints& left, const Joints& right, const SkeletonDef& skeleton,
                                const GifOptions& options = {}, double gap_m = 1.2);
void write_gif(const std::string& path, const Joints& joints, const SkeletonDef& skeleton,
               const GifOptions& options = {});

}  // namespace effort
