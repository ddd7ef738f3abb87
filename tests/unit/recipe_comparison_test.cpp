// Comparing two recipes' results: which is better follows each metric's direction, and for jerk
// the one closer to the real clips' value (generated motion may be smoother than mocap).
#include <gtest/gtest.h>

#include "framework/core/error.h"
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

// One own-effort result with a row per effort term, as `eval standard --runs ... --effort-term 0,1` writes.
Json result_with_terms() {
  auto gen = [](double term, double fid, double mae_peak) {
    return Json{{"name", "generated, effort term " + std::string(term == 0 ? "0.00" : "1.00")},
                {"training_seeds", 3},
                {"effort_term", term == 0 ? "0.00" : "1.00"},
                {"fid", interval(fid, 0.01, 3)},
                {"plausibility", {{"jerk", interval(80.0, 1.0, 3)}}},
                {"effort_mae", {{"peak", interval(mae_peak, 0.001, 3)}, {"collective", interval(1.0, 0.1, 3)}}}};
  };
  Json real = {{"name", kRealRowName}, {"training_seeds", 0}, {"plausibility", {{"jerk", interval(81.7, 0, 2)}}}};
  // The reconstructions' aggregate has no effort term: never a row "at term 0".
  Json recon = {{"name", "VAE reconstruction"},
                {"training_seeds", 3},
                {"effort_term", ""},
                {"fid", interval(0.01, 0.001, 3)},
                {"plausibility", {{"jerk", interval(95.0, 1.0, 3)}}}};
  return {{"rows", Json::array({real, recon, gen(0, 0.10, 0.030), gen(1, 0.20, 0.010)})}};
}

TEST(RecipeComparison, TheTermsCostComparesTwoRowsOfOneResultWithTheirEffortError) {
  const Json doc = result_with_terms();
  RowSelection select;
  select.by_term = true;
  select.a_term = 0, select.b_term = 1;
  const auto rows = compare_recipes(doc, "R", doc, "R", select);
  EXPECT_EQ(find(rows, "fid").row, "generated, effort term 0.00 / generated, effort term 1.00");
  EXPECT_DOUBLE_EQ(find(rows, "fid").test.diff, 0.10 - 0.20);
  EXPECT_EQ(find(rows, "fid").better, "A");              // the term costs FID
  EXPECT_EQ(find(rows, "effort_mae_peak").better, "B");  // and buys control
  EXPECT_DOUBLE_EQ(find(rows, "effort_mae_peak").test.mean_b, 0.010);
  EXPECT_EQ(find(rows, "effort_mae_collective").better, "");  // equal: neither
  for (const auto& r : rows) EXPECT_EQ(r.row, "generated, effort term 0.00 / generated, effort term 1.00");
  // The other way round: A's row at term 1 against B's at term 0.
  select.a_term = 1, select.b_term = 0;
  EXPECT_DOUBLE_EQ(find(compare_recipes(doc, "R", doc, "R", select), "fid").test.mean_a, 0.20);
  // Without a selection the rows are paired by name, each with itself.
  for (const auto& r : compare_recipes(doc, "R", doc, "R")) EXPECT_EQ(r.row.find(" / "), std::string::npos) << r.row;
  // A term no row was generated at is an error naming the file.
  select.b_term = 0.5;
  try {
    compare_recipes(doc, "R", doc, "R.json", select);
    FAIL() << "no row at term 0.5";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("R.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("0.50"), std::string::npos);
  }
}

// Caption-only rows carry no effort error: none is compared.
TEST(RecipeComparison, RowsWithoutAnEffortErrorCompareQualityOnly) {
  for (const auto& r : compare_recipes(result(0.1, 62.0), "A", result(0.3, 89.0), "B"))
    EXPECT_EQ(r.metric.find("effort_mae"), std::string::npos);
}

}  // namespace
}  // namespace effort
