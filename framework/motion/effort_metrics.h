#pragma once
// Effort metrics of the paper (Eq. 1-4): per joint the displacement between consecutive frames,
// per group the mean over its joints, then the peak (max over time) and the collective (sum).
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// The two metrics of one region (metres per frame at the table's frame rate; metres).
struct RegionEffort {
  std::string name;
  double peak = 0, collective = 0;
};

/// Effort metrics of one motion, per region of a grouping.
struct EffortTable {
  int fps = 20;
  int frames = 0;
  std::string grouping;
  std::vector<RegionEffort> regions;

  const RegionEffort& region(const std::string& name) const;
  /// {"fps":20,"frames":T,"groups":{"root":{"peak":..,"collective":..},...}}
  Json to_json() const;
  /// An aligned text table.
  std::string to_text() const;
};

/// Paper Eq. 1-4 on joints sampled at `fps` (the metrics are defined at 20 fps).
/// The frame rate the paper's metrics are taken at (HumanML3D's); motions at other rates are resampled first.
inline constexpr int kEffortFps = 20;

EffortTable compute_effort(const Joints& joints, const Grouping& grouping, int fps = 20);

}  // namespace effort
