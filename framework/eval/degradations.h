#pragma once
// The calibration ladder: known defects done to real motion (noise, dropped or repeated frames,
// time reversal, frozen parts, wrong speed, mirroring), each at increasing strength, so that a
// metric can be shown to see the difference it is used to claim. Torch-free, on joints.
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// One rung of the ladder: a family ("noise"), a level within it ("2 cm"), its rank in the
/// family (1 = mildest) and what it does to one clip's joints (20 fps, metres, Y up).
struct JointDegradation {
  std::string family, level;
  int rank = 1;
  std::function<Joints(const Joints&, std::mt19937_64&)> apply;
};

/// The ladder: noise 0.5 / 1 / 2 / 5 cm (Gaussian per coordinate, per frame and joint); dropped
/// frames 10 / 25 / 50 %; duplicated frames 10 / 25 / 50 % (the length kept); time reversed;
/// frozen: the left arm, both arms (each held at its first-frame offset from the spine), the
/// whole body (the first frame held); slower x0.85 / x0.7 and faster x1.15 / x1.3 (resampled);
/// left-right mirrored; sliding feet 0.5 / 1 / 2 cm a frame (the body glides over the floor
/// without stepping). `sk` must name SMPL's joints (smpl22 does).
std::vector<JointDegradation> calibration_ladder(const SkeletonDef& sk);

/// Gaussian noise of standard deviation `sigma` metres on every coordinate.
Joints add_joint_noise(const Joints& j, double sigma, std::mt19937_64& rng);
/// Removes `share` of the frames (never the first), chosen at random, keeping the order.
Joints drop_frames(const Joints& j, double share, std::mt19937_64& rng);
/// Repeats `share` of the frames once each, chosen at random, then cuts to the original length.
Joints duplicate_frames(const Joints& j, double share, std::mt19937_64& rng);
Joints reverse_time(const Joints& j);
/// Holds `joints` at their first-frame offset from `anchor`, which moves on (a part frozen on a
/// living body); an anchor of -1 holds the whole pose of frame 0.
Joints freeze_joints(const Joints& j, const std::vector<int>& joints, int anchor);
/// Played `speed` times as fast (linear resampling; 0.7 is slower).
Joints change_speed(const Joints& j, double speed);
/// The whole body carried along x by `metres_per_frame` a frame on top of its own motion: its
/// feet slide over the floor while they stand on it (foot skating without any step to explain it).
Joints glide(const Joints& j, double metres_per_frame);
/// Mirrored through the x = 0 plane, each l_ joint swapped with its r_ twin.
Joints mirror(const Joints& j, const SkeletonDef& sk);

}  // namespace effort
