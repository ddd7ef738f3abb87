// Comparing two recipes' results: which is better follows each metric's direction, and for jerk
// the one closer to the real clips' value (generated motion may be smoother than mocap).
#include <gtest/gtest.h>

#include "framework/core/json.h"
#include "framework/eval/recipe_comparison.h"
#include "framework/eval/standard.h"

namespace effort {
namespace {

Json interval(double mean, double sd, int n) { return {{"mean", mean}, {"half", sd}, {"sd", sd}, {"n", n}}; }

Json result(double fid, double jerk) {
  Json gen = {{"name", "generated"},
              {"training_seeds", 3},
              {"fid", interval(fid, 0.01, 3)},
              {"plausibility", {{"jerk", interval(jerk, 1.0, 3)}}}};
  Json real = {{"name", kRealRowName},
               {"training_seeds", 0},
               {"fid", interval(0, 0, 2)},
               {"plausibility", {{"jerk", interval(81.7, 0, 2)}}}};
  return {{"rows", Json::array({real, gen})}};
}

const MetricComparison& find(const std::vector<MetricComparison>& rows, const std::string& metric) {
  for (const auto& r : rows)
    if (r.metric == metric) return r;
  throw std::runtime_error("no " + metric);
}

TEST(RecipeComparison, BetterFollowsEachMetricAndJerkIsReadAgainstTheRealClips) {
  // A: lower FID, jerk 62 (smoother than mocap's 81.7); B: jerk 89, closer to the real value.
  const auto rows = compare_recipes(result(0.10, 62.0), "A", result(0.30, 89.0), "B");
  EXPECT_EQ(find(rows, "fid").better, "A");
  EXPECT_EQ(find(rows, "jerk").better, "B");
  EXPECT_LT(find(rows, "jerk").test.p, 0.05);
  // Both on the same side of the real value: the closer one, as lower-is-better would say.
  EXPECT_EQ(find(compare_recipes(result(0.1, 90.0), "A", result(0.1, 99.0), "B"), "jerk").better, "A");
}

}  // namespace
}  // namespace effort
