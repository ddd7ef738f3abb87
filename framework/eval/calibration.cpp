#include "framework/eval/calibration.h"

#include <cmath>
#include <map>
#include <sstream>

#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_registry.h"

namespace effort {

std::vector<CalibrationCheck> calibration_checks(const std::vector<CalibrationRow>& rows, const RealFloor& floor) {
  std::vector<std::string> families;
  std::map<std::string, std::map<int, const QualityRow*>> by_family;
  for (const auto& r : rows) {
    if (r.family.empty()) continue;
    if (!by_family.count(r.family)) families.push_back(r.family);
    by_family[r.family][r.rank] = &r.row;
  }
  std::vector<CalibrationCheck> out;
  for (const QualityMetric& m : quality_metrics())
    for (const auto& family : families) {
      CalibrationCheck c;
      c.metric = m.name;
      c.family = family;
      c.floor_mean = (floor.row.*m.field).mean;
      c.floor_sd = (floor.row.*m.field).sd;
      for (const auto& [rank, row] : by_family[family]) c.values.push_back((row->*m.field).mean);
      const double worse = m.higher_is_worse ? 1.0 : -1.0;
      c.monotone = !c.values.empty();
      for (size_t k = 0; k + 1 < c.values.size(); ++k)
        c.monotone = c.monotone && worse * (c.values[k + 1] - c.values[k]) >= 0;
      c.beyond_floor = !c.values.empty() && std::isfinite(c.floor_sd) && std::isfinite(c.values.back()) &&
                       worse * (c.values.back() - c.floor_mean) > 3 * c.floor_sd;
      c.ordered = c.monotone && c.beyond_floor;
      out.push_back(std::move(c));
    }
  return out;
}

Json Calibration::to_json() const {
  Json sane = Json::array(), out_rows = Json::array(), out_checks = Json::array();
  for (const auto& r : sanity) sane.push_back(r.to_json());
  for (const auto& r : rows)
    out_rows.push_back({{"family", r.family}, {"level", r.level}, {"rank", r.rank}, {"row", r.row.to_json()}});
  for (const auto& c : checks) {
    Json values = Json::array();
    for (double v : c.values) values.push_back(json_number(v));
    out_checks.push_back({{"metric", c.metric},
                          {"family", c.family},
                          {"values", values},
                          {"floor_mean", json_number(c.floor_mean)},
                          {"floor_sd", json_number(c.floor_sd)},
                          {"monotone", c.monotone},
                          {"beyond_floor", c.beyond_floor},
                          {"ordered", c.ordered}});
  }
  return {{"evaluator", evaluator},   {"split", split}, {"clips", clips},   {"repeats", repeats},  {"skipped", skipped},
          {"floor", floor.to_json()}, {"sanity", sane}, {"rows", out_rows}, {"checks", out_checks}};
}

std::string Calibration::to_text() const {
  std::ostringstream os;
  os << "calibration of the evaluator " << evaluator << " on " << clips << " real clip(s) of " << split << ", "
     << repeats << " repeat(s); floor: " << floor.draws << " draws of " << floor.sample << " of " << floor.pool << " "
     << floor.source << "\n";
  std::vector<QualityRow> shown = sanity;
  for (const auto& r : rows) {
    QualityRow q = r.row;
    q.name = r.family + ": " + r.level;
    shown.push_back(q);
  }
  os << quality_rows_text(shown, &floor);
  os << "what each metric sees (worse at every step and past the floor by 3 sd at the strongest level):\n";
  std::map<std::string, std::vector<std::string>> sees;
  std::vector<std::string> order;
  for (const auto& c : checks) {
    if (!sees.count(c.metric)) order.push_back(c.metric);
    auto& v = sees[c.metric];
    if (c.ordered) v.push_back(c.family);
  }
  for (const auto& m : order) os << "  " << m << ": " << (sees[m].empty() ? "nothing" : join(sees[m], ", ")) << "\n";
  return os.str();
}

// Calibration scores an evaluator, not a trained run: a sweep cannot run it per point.
EFFORT_PROTOCOL((ProtocolInfo{"calibrate", false, {}, {}}));

}  // namespace effort
