#pragma once
// `effort train-evaluator`: the text-motion evaluator of an experiment's `evaluator:` section,
// trained by the project's one trainer into a run folder of its own. Its report on real clips is
// eval's (write_evaluator_report).
#include <string>

#include "framework/core/config.h"

namespace effort {

struct EvaluatorTraining {
  long steps = 0;
  double best_val = 0;
};

/// Trains on the training split's original clips only (speed, held-still and region-warped
/// copies are left out whatever data.augmented says, and `config` is set so: the evaluator must
/// know real motion), validating on the val split's originals. `resume` continues from the
/// newest complete checkpoint.
EvaluatorTraining train_evaluator(Config& config, const std::string& run_dir, bool resume);

}  // namespace effort
