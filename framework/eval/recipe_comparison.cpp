#include "framework/eval/recipe_comparison.h"

#include <cmath>
#include <map>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/standard.h"

namespace effort {

std::map<std::string, const Json*> aggregate_rows_of(const Json& doc, const std::string& name) {
  if (!doc.is_object() || !doc.contains("rows") || !doc["rows"].is_array())
    throw Error(ErrorCode::kInvalidArgument, name, "not a standard.json (no rows)");
  std::map<std::string, const Json*> out;
  for (const auto& r : doc["rows"])
    if (r.is_object() && r.contains("training_seeds") && r["training_seeds"].is_number_integer() &&
        r["training_seeds"].get<int>() > 1 && r.contains("name") && r["name"].is_string())
      out[r["name"].get<std::string>()] = &r;
  return out;
}

double metric_part(const Json& row, const std::string& metric, const char* part) {
  if (row.contains(metric)) return json_double(row[metric], part);
  if (row.contains("plausibility") && row["plausibility"].is_object() && row["plausibility"].contains(metric))
    return json_double(row["plausibility"][metric], part);
  static const std::string kMae = "effort_mae_";
  if (metric.rfind(kMae, 0) == 0 && row.contains("effort_mae") && row["effort_mae"].is_object() &&
      row["effort_mae"].contains(metric.substr(kMae.size())))
    return json_double(row["effort_mae"][metric.substr(kMae.size())], part);
  return std::nan("");
}

namespace {

int count_at(const Json& row, const std::string& metric) {
  const double n = metric_part(row, metric, "n");
  return std::isfinite(n) && n >= 0 && n < 1e9 ? static_cast<int>(n) : 0;
}

// The effort error stands beside the quality metrics wherever both rows measured it.
const std::vector<QualityMetric>& control_metrics() {
  static const std::vector<QualityMetric> m = {{"effort_mae_peak", nullptr, true},
                                               {"effort_mae_collective", nullptr, true}};
  return m;
}

// The aggregate row generated at effort term `term`, by the text the row was written with (the
// weight with two decimals; real and reconstructed rows have none).
const Json* row_at_term(const std::map<std::string, const Json*>& rows, double term, const std::string& file) {
  std::string want = fixed(term, 2);
  if (want == "-0.00") want = "0.00";
  for (const auto& [name, row] : rows)
    if (json_text(*row, "effort_term") == want) return row;
  throw Error(ErrorCode::kInvalidArgument, file,
              "no generated row over training seeds at effort term " + fixed(term, 2) +
                  " (run `effort eval standard --runs R1,R2,R3 --effort-term ...` with it)");
}

}  // namespace

std::vector<MetricComparison> compare_recipes(const Json& a, const std::string& a_name, const Json& b,
                                              const std::string& b_name, const RowSelection& select) {
  const auto ra = aggregate_rows_of(a, a_name), rb = aggregate_rows_of(b, b_name);
  const Json* floor =
      a.contains("floor") && a["floor"].is_object() && a["floor"].contains("row") ? &a["floor"]["row"] : nullptr;
  // The real clips scored against themselves: what "closer to real" is measured from.
  const Json* real = nullptr;
  if (a.contains("rows") && a["rows"].is_array())
    for (const auto& r : a["rows"])
      if (r.is_object() && json_text(r, "name") == kRealRowName) real = &r;
  std::vector<std::pair<const Json*, const Json*>> pairs;
  if (select.by_term) {
    pairs.push_back({row_at_term(ra, select.a_term, a_name), row_at_term(rb, select.b_term, b_name)});
  } else {
    for (const auto& [name, row_a] : ra)
      if (auto it = rb.find(name); it != rb.end()) pairs.push_back({row_a, it->second});
  }
  std::vector<MetricComparison> out;
  for (const auto& [row_a, row_b_ptr] : pairs) {
    const Json& row_b = *row_b_ptr;
    const std::string name = json_text(*row_a, "name") == json_text(row_b, "name")
                                 ? json_text(*row_a, "name")
                                 : json_text(*row_a, "name") + " / " + json_text(row_b, "name");
    std::vector<QualityMetric> metrics = quality_metrics();
    for (const QualityMetric& m : control_metrics())
      if (std::isfinite(metric_part(*row_a, m.name, "mean")) && std::isfinite(metric_part(row_b, m.name, "mean")))
        metrics.push_back(m);
    for (const QualityMetric& m : metrics) {
      MetricComparison c;
      c.row = name;
      c.metric = m.name;
      c.test = welch_from_summary(metric_part(*row_a, m.name, "mean"), metric_part(*row_a, m.name, "sd"),
                                  count_at(*row_a, m.name), metric_part(row_b, m.name, "mean"),
                                  metric_part(row_b, m.name, "sd"), count_at(row_b, m.name));
      c.floor_sd = floor ? metric_part(*floor, m.name, "sd") : 0.0;
      if (c.test.diff != 0 && std::isfinite(c.test.diff)) {
        if (m.closer_to_real_is_better) {
          const double target = real ? metric_part(*real, m.name, "mean") : std::nan("");
          const double da = std::fabs(c.test.mean_a - target), db = std::fabs(c.test.mean_b - target);
          c.better = !std::isfinite(target) || da == db ? "" : da < db ? "A" : "B";
        } else {
          c.better = (c.test.diff < 0) == m.higher_is_worse ? "A" : "B";
        }
      }
      c.verdict = separation_verdict(c.test, c.floor_sd);
      out.push_back(c);
    }
  }
  if (out.empty())
    throw Error(ErrorCode::kInvalidArgument, a_name + " and " + b_name,
                "no generated row over training seeds in common (run `effort eval standard --runs R1,R2,R3` for each)");
  return out;
}

std::string comparison_markdown(const std::vector<MetricComparison>& rows, const std::string& a_name,
                                const std::string& b_name) {
  std::ostringstream os;
  os << "A: " << a_name << "\nB: " << b_name << "\n\n";
  os << "| row | metric | A (mean +- sd) | B (mean +- sd) | training seeds | Welch p | floor sd | better | verdict |\n";
  os << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& r : rows) {
    const WelchTest& w = r.test;
    os << "| " << r.row << " | " << r.metric << " | " << fixed(w.mean_a, 4) << " +- " << fixed(w.sd_a, 4) << " | "
       << fixed(w.mean_b, 4) << " +- " << fixed(w.sd_b, 4) << " | " << w.n_a << " / " << w.n_b << " | "
       << (std::isfinite(w.p) ? fixed(w.p, 4) : std::string("-")) << " | "
       << (std::isfinite(r.floor_sd) ? fixed(r.floor_sd, 4) : std::string("-")) << " | "
       << (r.better.empty() ? "-" : r.better) << " | " << r.verdict << " |\n";
  }
  return os.str();
}

}  // namespace effort
