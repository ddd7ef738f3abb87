#include "framework/eval/selectivity.h"

#include <cmath>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {

SelectivityTarget selectivity_target(const EvalPrompt& prompt, size_t target_index, const std::vector<EvalSample>& samples,
                                     const std::vector<bool>& carried) {
  SelectivityTarget t;
  t.prompt = prompt;
  t.target_index = target_index;
  t.by_region = prompt_consistency(prompt, samples);
  const auto& regions = t.by_region.regions;
  if (target_index >= regions.size())
    throw Error(ErrorCode::kInvalidArgument, "selectivity", "target region " + std::to_string(target_index) + " of " + std::to_string(regions.size()));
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
  t.leak_peak = others ? lp / others : 0;
  t.leak_collective = others ? lc / others : 0;
  if (t.free_regions) t.uncarried_peak /= t.free_regions, t.uncarried_collective /= t.free_regions;
  if (!samples.empty()) {
    double lo = samples[0].scale, hi = samples[0].scale;
    for (const auto& s : samples) lo = std::min(lo, s.scale), hi = std::max(hi, s.scale);
    double peak[2] = {0, 0}, coll[2] = {0, 0};
    int n[2] = {0, 0};
    for (const auto& s : samples) {
      const int k = s.scale == lo ? 0 : s.scale == hi ? 1 : -1;
      if (k < 0 || target_index >= s.effort.regions.size()) continue;
      peak[k] += s.effort.regions[target_index].peak;
      coll[k] += s.effort.regions[target_index].collective;
      ++n[k];
    }
    if (lo > 0 && hi > lo && n[0] && n[1]) {
      t.requested_gain = hi / lo;
      t.gain_peak = peak[0] > 0 ? (peak[1] / n[1]) / (peak[0] / n[0]) : 0;
      t.gain_collective = coll[0] > 0 ? (coll[1] / n[1]) / (coll[0] / n[0]) : 0;
    }
  }
  return t;
}

Selectivity summarise_selectivity(std::vector<SelectivityTarget> targets) {
  Selectivity s;
  s.targets = std::move(targets);
  if (s.targets.empty()) return s;
  double cp = 0, cc = 0;
  int with_free = 0;
  for (const auto& t : s.targets) {
    if (t.free_regions) {
      s.uncarried_peak += t.uncarried_peak;
      s.uncarried_collective += t.uncarried_collective;
      ++with_free;
    }
    s.target_peak_rho += t.by_region.peak[t.target_index].rho;
    s.target_collective_rho += t.by_region.collective[t.target_index].rho;
    s.leak_peak += t.leak_peak;
    s.leak_collective += t.leak_collective;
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
  if (with_free) s.uncarried_peak /= with_free, s.uncarried_collective /= with_free;
  s.controlled_peak_pct = 100 * cp / n;
  s.controlled_collective_pct = 100 * cc / n;
  s.gain_peak /= n;
  s.gain_collective /= n;
  s.requested_gain /= n;
  return s;
}

std::string Selectivity::to_json() const {
  std::ostringstream os;
  os.precision(10);
  os << "{\"summary\":{\"target_peak_rho\":" << target_peak_rho << ",\"target_collective_rho\":" << target_collective_rho
     << ",\"leakage_peak\":" << leak_peak << ",\"leakage_collective\":" << leak_collective << ",\"leakage_uncarried_peak\":" << uncarried_peak
     << ",\"leakage_uncarried_collective\":" << uncarried_collective << ",\"controlled_peak_pct\":" << controlled_peak_pct
     << ",\"controlled_collective_pct\":" << controlled_collective_pct << ",\"gain_peak\":" << gain_peak << ",\"gain_collective\":" << gain_collective
     << ",\"requested_gain\":" << requested_gain << ",\"targets\":" << targets.size() << "},\"per_target\":[";
  for (size_t i = 0; i < targets.size(); ++i) {
    const auto& t = targets[i];
    os << (i ? ",\n" : "\n") << "{\"prompt\":" << json_string(t.prompt.text) << ",\"category\":" << json_string(t.prompt.category)
       << ",\"target\":" << json_string(t.target) << ",\"peak\":" << spearman_json(t.by_region.peak[t.target_index])
       << ",\"collective\":" << spearman_json(t.by_region.collective[t.target_index]) << ",\"leakage_peak\":" << t.leak_peak
       << ",\"leakage_collective\":" << t.leak_collective << ",\"leakage_uncarried_peak\":" << t.uncarried_peak
       << ",\"leakage_uncarried_collective\":" << t.uncarried_collective << ",\"free_regions\":" << t.free_regions << ",\"gain_peak\":" << t.gain_peak << ",\"gain_collective\":" << t.gain_collective
       << ",\"requested_gain\":" << t.requested_gain << ",\"peak_rho_by_region\":{";
    for (size_t g = 0; g < t.by_region.regions.size(); ++g)
      os << (g ? "," : "") << json_string(t.by_region.regions[g]) << ":" << t.by_region.peak[g].rho;
    os << "},\"collective_rho_by_region\":{";
    for (size_t g = 0; g < t.by_region.regions.size(); ++g)
      os << (g ? "," : "") << json_string(t.by_region.regions[g]) << ":" << t.by_region.collective[g].rho;
    os << "}}";
  }
  os << "\n]}";
  return os.str();
}

}  // namespace effort
