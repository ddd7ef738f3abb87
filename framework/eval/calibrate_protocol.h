#pragma once
// `effort eval calibrate`: the evaluator's real test clips after every rung of the calibration
// ladder, scored exactly like a generated row, beside the independent real floor.
#include <cstdint>
#include <string>

#include "framework/eval/calibration.h"
#include "framework/eval/evaluator_run.h"

namespace effort {

struct CalibrateOptions {
  std::string split = "test", floor_split = "val";
  std::string data_root;  // "": the evaluator's data.root
  int repeats = 3;        // R-precision batches and Diversity pairs drawn anew per repeat
  int floor_draws = 20;
  int limit = 0;  // clips, evenly spaced over the split; 0: all
  uint64_t seed = 1;
};

Calibration run_calibration(EvaluatorRun& evaluator, const CalibrateOptions& options);

}  // namespace effort
