#pragma once
// The CLI's spelling of effort targets, shared by `effort sample` and `effort client generate`.
#include <string>
#include <utility>
#include <vector>

#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_request.h"

namespace effort::cli {

/// "--region NAME=0", "NAME=1.3" (a scale) or "NAME=peak:0.03,collective:2.5" (absolute); what
/// the values may be is resolve_request's business.
std::pair<std::string, RegionTarget> parse_region(const std::string& spec);

/// The requested-against-measured table both commands print, with how each metric was asked for
/// (`asked` [G * 2]: scale, absolute, still, held at the reference motion, or the overall scale).
void print_requested_and_measured(const EffortTable& requested, const EffortTable& measured, const std::vector<Asked>& asked);

}  // namespace effort::cli
