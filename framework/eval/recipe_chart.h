#pragma once
// The quality table as a picture: for each metric a panel with one line per recipe (the mean over
// training seeds and its Student-t 95 % interval) over the grey band of the independent real floor
// (val originals against the test clips: mean +- sd), so that which gaps are larger than the floor's
// own spread can be seen at a glance.
#include <string>
#include <utility>
#include <vector>

#include "framework/core/canvas.h"
#include "framework/core/json_fwd.h"

namespace effort {

/// One recipe: its label and its standard.json (`effort eval standard --runs`).
struct ChartRecipe {
  std::string label;
  const Json* result = nullptr;
};

/// The panels of `row` (an aggregate row's name, e.g. "generated, effort term 0.00") for the
/// metrics in `metrics`; the floor is the first recipe's. An Error names a recipe without the row.
Canvas recipe_chart(const std::vector<ChartRecipe>& recipes, const std::string& row,
                    const std::vector<std::string>& metrics);

}  // namespace effort
