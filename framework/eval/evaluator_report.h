#pragma once
// The report of a trained evaluator: its best weights scored on the test split's original clips
// (real-vs-real R-precision, content and style retrieval) into run_dir/evaluator.json.
#include <string>

#include "framework/core/config.h"

namespace effort {

/// `steps` and `best_val` are the training's, recorded in the report. Written last: its presence
/// says the evaluator finished.
void write_evaluator_report(const Config& config, const std::string& run_dir, long steps, double best_val);

}  // namespace effort
