#pragma once
// The CLI's spelling of effort targets, shared by `effort sample` and `effort client generate`.
#include <string>
#include <utility>

#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_request.h"

namespace effort::cli {

/// "--region NAME=0", "NAME=1.3" (a scale) or "NAME=peak:0.03,collective:2.5" (absolute); what
/// the values may be is resolve_request's business.
std::pair<std::string, RegionTarget> parse_region(const std::string& spec);

/// The requested-against-measured table both commands print.
void print_requested_and_measured(const EffortTable& requested, const EffortTable& measured);

}  // namespace effort::cli
