#pragma once
// `effort eval report`: the evaluations of a sweep's points side by side, as Markdown tables
// (the analogues of the paper's Tables III and S2) or as one JSON document.
#include <string>

namespace effort {

/// Reads DIR/sweep.json and each point's DIR/NAME/eval/*.json; a point without an evaluation
/// shows "-" there. An Error names a missing or malformed file.
std::string sweep_report_markdown(const std::string& sweep_dir);
std::string sweep_report_json(const std::string& sweep_dir);

}  // namespace effort
