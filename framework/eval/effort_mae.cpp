#include "framework/eval/effort_mae.h"

#include <cmath>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_registry.h"

namespace effort {

MaeRow mae_row(const std::vector<EffortTable>& truth, const std::vector<EffortTable>& generated) {
  if (truth.size() != generated.size())
    throw Error(ErrorCode::kInvalidArgument, "effort-mae",
                std::to_string(generated.size()) + " generated motions for " + std::to_string(truth.size()) + " clips");
  MaeRow row;
  if (truth.empty()) return row;
  const size_t g = truth[0].regions.size();
  row.peak.assign(g, 0);
  row.collective.assign(g, 0);
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i].regions.size() != g || generated[i].regions.size() != g)
      throw Error(ErrorCode::kInvalidArgument, "effort-mae",
                  "motion " + std::to_string(i) + " has another number of regions");
    for (size_t r = 0; r < g; ++r) {
      if (truth[i].regions[r].name != generated[i].regions[r].name)
        throw Error(ErrorCode::kInvalidArgument, "effort-mae",
                    "region " + truth[i].regions[r].name + " paired with " + generated[i].regions[r].name);
      for (double v : {generated[i].regions[r].peak, generated[i].regions[r].collective, truth[i].regions[r].peak,
                       truth[i].regions[r].collective})
        if (!std::isfinite(v))
          throw Error(
              ErrorCode::kInvalidArgument, "effort-mae",
              "motion " + std::to_string(i) + ", region " + truth[i].regions[r].name + ": effort is not finite");
      row.peak[r] += std::fabs(generated[i].regions[r].peak - truth[i].regions[r].peak);
      row.collective[r] += std::fabs(generated[i].regions[r].collective - truth[i].regions[r].collective);
    }
  }
  const double n = static_cast<double>(truth.size());
  for (size_t r = 0; r < g; ++r) {
    row.peak[r] /= n;
    row.collective[r] /= n;
    row.peak_mean += row.peak[r] / static_cast<double>(g);
    row.collective_mean += row.collective[r] / static_cast<double>(g);
  }
  return row;
}

EffortMae effort_mae(const std::vector<EffortTable>& truth, const std::vector<EffortTable>& requested,
                     const std::vector<EffortTable>& typical) {
  EffortMae m;
  m.clips = static_cast<int>(truth.size());
  if (!truth.empty())
    for (const auto& r : truth[0].regions) m.regions.push_back(r.name);
  m.requested = mae_row(truth, requested);
  m.typical = mae_row(truth, typical);
  return m;
}

Json EffortMae::to_json() const {
  auto row = [&](const MaeRow& r) {
    Json per_region = Json::object();
    for (size_t g = 0; g < regions.size() && g < r.peak.size(); ++g)
      per_region[regions[g]] = {{"peak", json_number(r.peak[g])}, {"collective", json_number(r.collective[g])}};
    return Json{
        {"peak", json_number(r.peak_mean)}, {"collective", json_number(r.collective_mean)}, {"per_region", per_region}};
  };
  return {{"split", split},
          {"clips", clips},
          {"skipped", skipped},
          {"units", "peak m/frame at 20 fps, collective m"},
          {"requested", row(requested)},
          {"typical", row(typical)},
          {"foot_skate",
           {{"clips", json_number(clips_plausibility.foot_skate)},
            {"requested", json_number(requested_plausibility.foot_skate)},
            {"typical", json_number(typical_plausibility.foot_skate)}}},
          {"plausibility",
           {{"clips", clips_plausibility.to_json()},
            {"requested", requested_plausibility.to_json()},
            {"typical", typical_plausibility.to_json()}}}};
}

namespace {
using Cells = std::vector<std::vector<std::string>>;
EFFORT_PROTOCOL((ProtocolInfo{
    "effort-mae",
    true,
    {"limit"},
    {ReportColumns{"control", 10, {"MAE peak", "MAE coll."}, [](const Json& m) {
                     auto mae = [&](const char* metric, int digits) {
                       const std::string asked = report_number(m, {"requested", metric}, digits);
                       return asked == "-" ? asked : asked + " (" + report_number(m, {"typical", metric}, digits) + ")";
                     };
                     return Cells{{mae("peak", 4), mae("collective", 3)}};
                   }}}}));
}  // namespace

}  // namespace effort
