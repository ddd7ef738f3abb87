#pragma once
// `effort eval calibrate`: the real test clips scored like a generated set after each rung of a
// ladder of known defects (degradations.h), and checks of which metric sees which defect: a
// metric is used for a claim about what a family changes only where it passes that family's check.
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/eval/standard.h"

namespace effort {

/// One scored rung: its family, level and rank (1 = mildest), or a sanity row (family "").
struct CalibrationRow {
  std::string family, level;
  int rank = 0;
  QualityRow row;
};

/// Whether `metric` sees `family`: it gets worse (or stays) at every step up the family's
/// levels (`monotone`) and its strongest level is worse than the floor's mean by more than 3 of
/// the floor's sds (`beyond_floor`); `ordered` is both.
struct CalibrationCheck {
  std::string metric, family;
  std::vector<double> values;  // by rank
  double floor_mean = 0, floor_sd = 0;
  bool monotone = false, beyond_floor = false, ordered = false;
};

/// Every (metric of quality_metrics(), family) pair of the rows, in order of first appearance.
std::vector<CalibrationCheck> calibration_checks(const std::vector<CalibrationRow>& rows, const RealFloor& floor);

struct Calibration {
  std::string evaluator, split;
  int clips = 0, repeats = 0;
  int skipped = 0;  // clips a caption swap or the lookup found no exact partner for (another was taken)
  RealFloor floor;
  std::vector<QualityRow> sanity;  // the real clips against themselves, and their round trip through joints
  std::vector<CalibrationRow> rows;
  std::vector<CalibrationCheck> checks;
  Json to_json() const;
  std::string to_text() const;
};

}  // namespace effort
