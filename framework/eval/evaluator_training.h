#pragma once
// `effort train-evaluator`: the text-motion evaluator of an experiment's `evaluator:` section,
// trained by the project's one trainer into a run folder of its own.
#include <string>

#include "framework/core/config.h"

namespace effort {

/// Trains on the training split's original clips only (speed, held-still and region-warped
/// copies are left out whatever data.augmented says: the evaluator must know real motion),
/// validating on the val split's originals; then scores the best weights on the test split's
/// originals (real-vs-real R-precision, content and style retrieval) into run_dir/evaluator.json.
/// `resume` continues from the newest complete checkpoint.
void train_evaluator(Config config, const std::string& run_dir, bool resume);

}  // namespace effort
