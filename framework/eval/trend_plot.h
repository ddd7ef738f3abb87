#pragma once
// Trend plots like the paper's Fig. 3: per prompt, every region's measured peak and collective
// (seed-averaged, relative to its value at scale 1) against the requested scale.
#include <string>
#include <vector>

#include "framework/core/canvas.h"
#include "framework/eval/consistency.h"

namespace effort {

/// One prompt's plot: a peak panel and a collective panel, a line per region, with a legend.
Canvas trend_plot(const PromptConsistency& prompt);

/// Writes DIR/NN-slug.png for every prompt; returns the paths.
std::vector<std::string> write_trend_plots(const Consistency& c, const std::string& dir);

}  // namespace effort
