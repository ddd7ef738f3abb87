#include "framework/eval/selectivity.h"

#include <cmath>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_registry.h"

namespace effort {

SelectivityTarget selectivity_target(const EvalPrompt& prompt, size_t target_index,
                                     const std::vector<EvalSample>& samples, const std::vector<bool>& carried) {
  SelectivityTarget t;
  t.prompt = prompt;
  t.target_index = target_index;
  t.by_region = prompt_consistency(prompt, samples);
  const auto& regions = t.by_region.regions;
  if (target_index >= regions.size())
    throw Error(ErrorCode::kInvalidArgument, "selectivity",
                "target region " + std::to_string(target_index) + " of " + std::to_string(regions.size()));
  t.target = regions[target_index];
  double lp = 0, lc = 0;
  int others = 0;
  for (size_t g = 0; g < regions.size(); ++g) {
    if (g == target_index) continue;
    // A region whose effort did not change at all (undefined rho, reported 0) leaked nothing.
    lp += std::fabs(t.by_region.peak[g].rho);
    lc += std::fabs(t.by_region.collective[g].rho);
    ++others;
    if (g < carried.size() && carried[g]) continue;
    t.uncarried_peak += std::fabs(t.by_region.peak[g].rho);
    t.uncarried_collective += std::fabs(t.by_region.collective[g].rho);
    ++t.free_regions;
  }
  t.leak_noise_floor = mean_abs_rho_independent(t.by_region.peak[target_index].n);
  t.leak_peak = others ? lp / others : 0;
  t.leak_collective = others ? lc / others : 0;
  if (t.free_regions) t.uncarried_peak /= t.free_regions, t.uncarried_collective /= t.free_regions;
  if (!samples.empty()) {
    double lo = samples[0].scale, hi = samples[0].scale;
    for (const auto& s : samples) lo = std::min(lo, s.scale), hi = std::max(hi, s.scale);
    const size_t n = regions.size();
    std::vector<double> peak[2] = {std::vector<double>(n, 0), std::vector<double>(n, 0)}, coll[2] = {peak[0], peak[0]};
    int count[2] = {0, 0};
    for (const auto& s : samples) {
      const int k = s.scale == lo ? 0 : s.scale == hi ? 1 : -1;
      if (k < 0 || s.effort.regions.size() < n) continue;
      for (size_t g = 0; g < n; ++g)
        peak[k][g] += s.effort.regions[g].peak, coll[k][g] += s.effort.regions[g].collective;
      ++count[k];
    }
    if (lo > 0 && hi > lo && count[0] && count[1]) {
      t.requested_gain = hi / lo;
      // Seed means cancel in the ratio: the sums at each end have the same count of seeds.
      auto ratio = [&](const std::vector<double>* v, size_t g) {
        return v[0][g] > 0 ? (v[1][g] / count[1]) / (v[0][g] / count[0]) : 0.0;
      };
      for (size_t g = 0; g < n; ++g)
        t.region_gain_peak.push_back(ratio(peak, g)), t.region_gain_collective.push_back(ratio(coll, g));
      t.gain_peak = t.region_gain_peak[target_index];
      t.gain_collective = t.region_gain_collective[target_index];
      int others = 0, free = 0;
      for (size_t g = 0; g < n; ++g) {
        if (g == target_index) continue;
        // A region that never moved at the smallest scale has no gain; it is counted as unchanged.
        const double dp = t.region_gain_peak[g] > 0 ? std::fabs(t.region_gain_peak[g] - 1) : 0;
        const double dc = t.region_gain_collective[g] > 0 ? std::fabs(t.region_gain_collective[g] - 1) : 0;
        t.others_change_peak += dp, t.others_change_collective += dc, ++others;
        if (g < carried.size() && carried[g]) continue;
        t.uncarried_change_peak += dp, t.uncarried_change_collective += dc, ++free;
      }
      if (others) t.others_change_peak /= others, t.others_change_collective /= others;
      if (free) t.uncarried_change_peak /= free, t.uncarried_change_collective /= free;
    }
  }
  return t;
}

Selectivity summarise_selectivity(std::vector<SelectivityTarget> targets, int bootstrap) {
  Selectivity s;
  s.targets = std::move(targets);
  if (s.targets.empty()) return s;
  std::vector<ElasticityInput> inputs;
  for (const auto& t : s.targets) inputs.push_back({t.prompt.text, t.target_index, &t.by_region.samples});
  s.elasticity = summarise_elasticity(inputs, &s.slopes, bootstrap);
  double cp = 0, cc = 0;
  int with_free = 0;
  for (const auto& t : s.targets) {
    if (t.free_regions) {
      s.uncarried_peak += t.uncarried_peak;
      s.uncarried_collective += t.uncarried_collective;
      s.uncarried_change_peak += t.uncarried_change_peak;
      s.uncarried_change_collective += t.uncarried_change_collective;
      ++with_free;
    }
    s.others_change_peak += t.others_change_peak;
    s.others_change_collective += t.others_change_collective;
    s.target_peak_rho += t.by_region.peak[t.target_index].rho;
    s.target_collective_rho += t.by_region.collective[t.target_index].rho;
    s.leak_peak += t.leak_peak;
    s.leak_collective += t.leak_collective;
    s.leak_noise_floor += t.leak_noise_floor;
    cp += controlled(t.by_region.peak[t.target_index]);
    cc += controlled(t.by_region.collective[t.target_index]);
    s.gain_peak += t.gain_peak;
    s.gain_collective += t.gain_collective;
    s.requested_gain += t.requested_gain;
  }
  const double n = static_cast<double>(s.targets.size());
  s.target_peak_rho /= n;
  s.target_collective_rho /= n;
  s.leak_peak /= n;
  s.leak_collective /= n;
  s.leak_noise_floor /= n;
  if (with_free) {
    s.uncarried_peak /= with_free, s.uncarried_collective /= with_free;
    s.uncarried_change_peak /= with_free, s.uncarried_change_collective /= with_free;
  }
  s.controlled_peak_pct = 100 * cp / n;
  s.controlled_collective_pct = 100 * cc / n;
  s.gain_peak /= n;
  s.others_change_peak /= n;
  s.others_change_collective /= n;
  s.gain_collective /= n;
  s.requested_gain /= n;
  return s;
}

Json Selectivity::to_json() const {
  Json per_target = Json::array();
  for (size_t i = 0; i < targets.size(); ++i) {
    const auto& t = targets[i];
    const auto& regions = t.by_region.regions;
    auto by_region = [&](const std::vector<double>& values) {
      Json o = Json::object();
      for (size_t g = 0; g < values.size() && g < regions.size(); ++g) o[regions[g]] = json_number(values[g]);
      return o;
    };
    auto rho_by_region = [&](const std::vector<Spearman>& rhos) {
      Json o = Json::object();
      for (size_t g = 0; g < regions.size(); ++g) o[regions[g]] = json_number(rhos[g].rho);
      return o;
    };
    Json row = {{"prompt", t.prompt.text},
                {"category", t.prompt.category},
                {"target", t.target},
                {"peak", spearman_json(t.by_region.peak[t.target_index])},
                {"collective", spearman_json(t.by_region.collective[t.target_index])},
                {"leakage_peak", json_number(t.leak_peak)},
                {"leakage_collective", json_number(t.leak_collective)},
                {"leakage_noise_floor", json_number(t.leak_noise_floor)},
                {"leakage_uncarried_peak", json_number(t.uncarried_peak)},
                {"leakage_uncarried_collective", json_number(t.uncarried_collective)},
                {"free_regions", t.free_regions},
                {"others_change_peak", json_number(t.others_change_peak)},
                {"others_change_collective", json_number(t.others_change_collective)},
                {"uncarried_change_peak", json_number(t.uncarried_change_peak)},
                {"gain_peak", json_number(t.gain_peak)},
                {"gain_collective", json_number(t.gain_collective)},
                {"requested_gain", json_number(t.requested_gain)},
                {"peak_rho_by_region", rho_by_region(t.by_region.peak)},
                {"collective_rho_by_region", rho_by_region(t.by_region.collective)},
                {"peak_gain_by_region", by_region(t.region_gain_peak)},
                {"collective_gain_by_region", by_region(t.region_gain_collective)}};
    if (i < slopes.size()) {
      row["peak_slope_by_region"] = by_region(slopes[i].peak);
      row["collective_slope_by_region"] = by_region(slopes[i].collective);
      row["peak_slope_p_by_region"] = by_region(slopes[i].peak_p);
      row["collective_slope_p_by_region"] = by_region(slopes[i].collective_p);
    }
    per_target.push_back(std::move(row));
  }
  return {{"summary",
           {{"target_peak_rho", json_number(target_peak_rho)},
            {"target_collective_rho", json_number(target_collective_rho)},
            {"leakage_peak", json_number(leak_peak)},
            {"leakage_collective", json_number(leak_collective)},
            {"leakage_noise_floor", json_number(leak_noise_floor)},
            {"leakage_uncarried_peak", json_number(uncarried_peak)},
            {"leakage_uncarried_collective", json_number(uncarried_collective)},
            {"others_change_peak", json_number(others_change_peak)},
            {"others_change_collective", json_number(others_change_collective)},
            {"uncarried_change_peak", json_number(uncarried_change_peak)},
            {"uncarried_change_collective", json_number(uncarried_change_collective)},
            {"controlled_peak_pct", json_number(controlled_peak_pct)},
            {"controlled_collective_pct", json_number(controlled_collective_pct)},
            {"gain_peak", json_number(gain_peak)},
            {"gain_collective", json_number(gain_collective)},
            {"requested_gain", json_number(requested_gain)},
            {"targets", targets.size()},
            {"elasticity", elasticity.to_json()},
            {"plausibility", has_plausibility ? plausibility.to_json() : Json()}}},
          {"per_target", per_target}};
}

namespace {
using Cells = std::vector<std::vector<std::string>>;
std::string estimate(const Json& s, const char* key, int digits) {
  const std::string v = report_number(s, {"summary", "elasticity", key, "value"}, digits);
  return v == "-" ? v
                  : v + " [" + report_number(s, {"summary", "elasticity", key, "lo"}, digits) + ", " +
                        report_number(s, {"summary", "elasticity", key, "hi"}, digits) + "]";
}
EFFORT_PROTOCOL((ProtocolInfo{
    "selectivity",
    true,
    {"prompts"},
    {ReportColumns{"selectivity",
                   20,
                   {"target rho peak", "leakage peak", "target rho coll.", "leakage coll.", "uncarried leak. peak",
                    "gain peak", "selective peak %"},
                   [](const Json& s) {
                     return Cells{{report_number(s, {"summary", "target_peak_rho"}, 3),
                                   report_number(s, {"summary", "leakage_peak"}, 3),
                                   report_number(s, {"summary", "target_collective_rho"}, 3),
                                   report_number(s, {"summary", "leakage_collective"}, 3),
                                   report_number(s, {"summary", "leakage_uncarried_peak"}, 3),
                                   report_number(s, {"summary", "gain_peak"}, 2),
                                   report_number(s, {"summary", "controlled_peak_pct"}, 1)}};
                   }},
     ReportColumns{"elasticity",
                   10,
                   {"target slope peak", "target slope coll.", "leakage peak", "leakage coll."},
                   [](const Json& s) {
                     return Cells{{estimate(s, "target_peak", 3), estimate(s, "target_collective", 3),
                                   estimate(s, "leakage_peak", 3), estimate(s, "leakage_collective", 3)}};
                   }}}}));
}  // namespace

}  // namespace effort
