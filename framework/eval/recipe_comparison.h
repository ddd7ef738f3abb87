#pragma once
// `effort eval report --compare A,B`: two recipes' quality tables over training seeds (each the
// standard.json of `effort eval standard --runs`) compared metric by metric with Welch's t-test,
// each difference written "separated" or "not separated at this sample size".
#include <map>
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/eval/two_sample.h"

namespace effort {

/// One metric of one generated row, recipe A against recipe B.
struct MetricComparison {
  std::string row, metric;
  WelchTest test;
  double floor_sd = 0;  // the metric's spread between independent real samples (A's floor)
  std::string better;   // "A", "B" or "" (no difference)
  std::string verdict;  // separation_verdict()
};

/// A standard.json's rows aggregated over training seeds (training_seeds > 1), by name; an Error
/// names a file that is not a standard.json.
std::map<std::string, const Json*> aggregate_rows_of(const Json& doc, const std::string& name);
/// Part `part` ("mean", "half", "sd", "n") of a metric's interval in a row (the plausibility
/// measures sit under "plausibility", the effort error's as effort_mae_peak and
/// effort_mae_collective under "effort_mae"); NaN where absent.
double metric_part(const Json& row, const std::string& metric, const char* part);

/// Which aggregate rows are compared: those of one name in both results (the default), or the one
/// generated at effort term `a_term` in A against the one at `b_term` in B (A and B may be the same
/// result: the term's cost on the same requests).
struct RowSelection {
  bool by_term = false;
  double a_term = 0, b_term = 0;
};

/// The aggregate rows (training_seeds > 1) selected in both results, for every metric of
/// quality_metrics() and, where both rows carry it, the effort error of the motions (the control
/// number beside their quality). An Error names a file that holds no such row.
std::vector<MetricComparison> compare_recipes(const Json& a, const std::string& a_name, const Json& b,
                                              const std::string& b_name, const RowSelection& select = {});

/// The comparison as a Markdown table (row, metric, A, B, p, the sample size, the verdict).
std::string comparison_markdown(const std::vector<MetricComparison>& rows, const std::string& a_name,
                                const std::string& b_name);

}  // namespace effort
