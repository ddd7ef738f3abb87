#pragma once
// Effort metric MAE (paper S2-B1): each test clip generated from its caption, its length and
// its own measured effort; the mean absolute error of the generated motion's peak and
// collective per region against the clip's, over all clips. The same for requests at the
// typical effort (every scale 1) is the reference row: control earns a lower error than it.
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/plausibility.h"

namespace effort {

/// Mean absolute errors of one way of asking.
struct MaeRow {
  std::vector<double> peak, collective;       // per region
  double peak_mean = 0, collective_mean = 0;  // over regions
};

struct EffortMae {
  std::vector<std::string> regions;
  std::string split;
  int clips = 0;
  int skipped = 0;  // clips whose effort is beyond the run's request limits
  MaeRow requested, typical;
  /// Mean plausibility (framework/motion/plausibility.h: foot skating, floor penetration and
  /// floating, jerk, bone-length deviation) of the clips and of the motions generated each way:
  /// what steering toward an effort costs.
  Plausibility clips_plausibility, requested_plausibility, typical_plausibility;
  Json to_json() const;
};

/// MAE of `generated` against `truth` (paired, same regions); an Error if they do not pair.
MaeRow mae_row(const std::vector<EffortTable>& truth, const std::vector<EffortTable>& generated);

EffortMae effort_mae(const std::vector<EffortTable>& truth, const std::vector<EffortTable>& requested,
                     const std::vector<EffortTable>& typical);

}  // namespace effort
