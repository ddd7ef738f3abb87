#pragma once
// Pacing augmentation of the paper (III-E) and frame-rate resampling, on joint positions.
#include "framework/motion/joints.h"

namespace effort {

/// Faster motion: keeps one frame, drops the next k, and so on (k in {1, 2} in the paper).
Joints speed_up(const Joints& j, int k);
/// Slower motion: inserts m linearly interpolated frames between consecutive frames.
Joints slow_down(const Joints& j, int m);
/// Linear resampling from one frame rate to another (e.g. 30 -> 20 fps); keeps the duration.
Joints resample(const Joints& j, double from_fps, double to_fps);

}  // namespace effort
