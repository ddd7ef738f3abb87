#pragma once
// Computational Laban effort descriptors (paper S2-B3, after Samadani et al.), standardised to
// peak magnitudes over a motion: Weight = peak kinetic energy max_t sum_j |v_tj|^2, Time = peak
// net acceleration max_t sum_j |a_tj|, Flow = peak jerk max_t sum_j |j_tj|, from finite
// differences of joint positions (m/s, m/s^2, m/s^3 at the motion's frame rate; unit masses).
#include "framework/motion/joints.h"

namespace effort {

struct LabanEffort {
  double weight = 0, time = 0, flow = 0;
};

/// The three descriptors of a motion of at least 4 frames at `fps`.
LabanEffort laban_effort(const Joints& joints, double fps = 20.0);

}  // namespace effort
