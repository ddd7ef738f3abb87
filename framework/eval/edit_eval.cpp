#include "framework/eval/edit_eval.h"

#include <algorithm>
#include <cmath>

#include "framework/core/json.h"
#include "framework/eval/protocol_registry.h"

namespace effort {

double relative_error(double got, double asked) { return std::abs(got / std::max(asked, 1e-9) - 1); }

void EditTally::add(const EditRecord& e) {
  const double pe = relative_error(e.peak_got, e.peak_asked);
  const double ce = relative_error(e.collective_got, e.collective_asked);
  ++sum_.edits;
  sum_.peak_error += pe, sum_.collective_error += ce;
  sum_.peak_within += pe <= kPeakBound ? 1 : 0, sum_.collective_within += ce <= kCollectiveBound ? 1 : 0;
  sum_.untouched_m += e.untouched_m, sum_.reconstruction_m += e.reconstruction_m;
  sum_.untouched_local_m += e.untouched_local_m, sum_.reconstruction_local_m += e.reconstruction_local_m;
  sum_.skate += e.skate, sum_.reconstruction_skate += e.reconstruction_skate;
  sum_.floating += e.floating, sum_.reconstruction_floating += e.reconstruction_floating;
  sum_.jerk += e.jerk, sum_.reconstruction_jerk += e.reconstruction_jerk;
  const double rpe = relative_error(e.reconstruction_peak, e.input_peak);
  const double rce = relative_error(e.reconstruction_collective, e.input_collective);
  sum_.reconstruction_peak_error += rpe, sum_.reconstruction_collective_error += rce;
  sum_.reconstruction_peak_within += rpe <= kPeakBound ? 1 : 0;
  sum_.reconstruction_collective_within += rce <= kCollectiveBound ? 1 : 0;
}

EditScores EditTally::mean(const std::string& region) const {
  EditScores m = sum_;
  m.region = region;
  const double n = std::max(1, sum_.edits);
  for (double* v :
       {&m.peak_error, &m.collective_error, &m.peak_within, &m.collective_within, &m.untouched_m, &m.reconstruction_m,
        &m.untouched_local_m, &m.reconstruction_local_m, &m.skate, &m.reconstruction_skate, &m.floating,
        &m.reconstruction_floating, &m.jerk, &m.reconstruction_jerk, &m.reconstruction_peak_error,
        &m.reconstruction_collective_error, &m.reconstruction_peak_within, &m.reconstruction_collective_within})
    *v /= n;
  m.excess_m = m.untouched_m - m.reconstruction_m;
  m.excess_local_m = m.untouched_local_m - m.reconstruction_local_m;
  return m;
}

Json EditScores::to_json() const {
  return Json{{"region", region},
              {"edits", edits},
              {"peak_error", json_number(peak_error)},
              {"collective_error", json_number(collective_error)},
              {"peak_within_15pct", json_number(peak_within)},
              {"collective_within_25pct", json_number(collective_within)},
              {"untouched_distance_m", json_number(untouched_m)},
              {"reconstruction_distance_m", json_number(reconstruction_m)},
              {"excess_distance_m", json_number(excess_m)},
              {"untouched_local_distance_m", json_number(untouched_local_m)},
              {"reconstruction_local_distance_m", json_number(reconstruction_local_m)},
              {"excess_local_distance_m", json_number(excess_local_m)},
              {"foot_skate", json_number(skate)},
              {"reconstruction_foot_skate", json_number(reconstruction_skate)},
              {"floating_m", json_number(floating)},
              {"reconstruction_floating_m", json_number(reconstruction_floating)},
              {"jerk", json_number(jerk)},
              {"reconstruction_jerk", json_number(reconstruction_jerk)},
              {"reconstruction_peak_error", json_number(reconstruction_peak_error)},
              {"reconstruction_collective_error", json_number(reconstruction_collective_error)},
              {"reconstruction_peak_within_15pct", json_number(reconstruction_peak_within)},
              {"reconstruction_collective_within_25pct", json_number(reconstruction_collective_within)}};
}

Json TransferScores::to_json() const {
  return Json{{"transfers", transfers},
              {"regions", regions},
              {"peak_error", json_number(peak_error)},
              {"collective_error", json_number(collective_error)},
              {"peak_within_15pct", json_number(peak_within)},
              {"collective_within_25pct", json_number(collective_within)}};
}

Json EditEval::to_json() const {
  Json regions = Json::array();
  for (const auto& r : per_region) regions.push_back(r.to_json());
  Json records = Json::array();
  for (const auto& e : edits)
    records.push_back(
        Json{{"clip", e.clip},
             {"region", e.region},
             {"seed", e.seed},
             {"input", {{"peak", json_number(e.input_peak)}, {"collective", json_number(e.input_collective)}}},
             {"asked", {{"peak", json_number(e.peak_asked)}, {"collective", json_number(e.collective_asked)}}},
             {"got", {{"peak", json_number(e.peak_got)}, {"collective", json_number(e.collective_got)}}},
             {"reconstruction",
              {{"peak", json_number(e.reconstruction_peak)}, {"collective", json_number(e.reconstruction_collective)}}},
             {"foot_skate", json_number(e.skate)},
             {"reconstruction_foot_skate", json_number(e.reconstruction_skate)},
             {"floating_m", json_number(e.floating)},
             {"reconstruction_floating_m", json_number(e.reconstruction_floating)},
             {"jerk", json_number(e.jerk)},
             {"reconstruction_jerk", json_number(e.reconstruction_jerk)},
             {"untouched_distance_m", json_number(e.untouched_m)},
             {"reconstruction_distance_m", json_number(e.reconstruction_m)},
             {"untouched_local_distance_m", json_number(e.untouched_local_m)},
             {"reconstruction_local_distance_m", json_number(e.reconstruction_local_m)}});
  return Json{{"protocol", "edit"}, {"split", split},       {"clips", clips},
              {"scale", scale},     {"strength", strength}, {"keep_unnamed", keep_unnamed},
              {"steps", steps},     {"seeds", seeds},       {"all", all.to_json()},
              {"regions", regions}, {"edits", records},     {"transfer", transfer.to_json()}};
}

namespace {
using Cells = std::vector<std::vector<std::string>>;
EFFORT_PROTOCOL((ProtocolInfo{
    "edit",
    true,
    {"limit"},
    {ReportColumns{
        "control", 40, {"edit peak err", "edit untouched +m"}, [](const Json& m) {
          return Cells{{report_number(m, {"all", "peak_error"}, 3), report_number(m, {"all", "excess_distance_m"}, 4)}};
        }}}}));
}  // namespace

}  // namespace effort
