#include "framework/eval/modulation_protocol.h"

#include <algorithm>

#include "framework/eval/sampling_protocol.h"

namespace effort {

EffortRequest modulation_request(const Scenario& scenario, const ProtocolOptions& o, int seed,
                                 const EffortNormaliser& norm, const RequestLimits& lim) {
  EffortRequest q = protocol_request(scenario.prompt, o, seed);
  // A scenario states relative (peak, collective) per region, each metric on its own: a metric
  // off typical is named as the absolute value it means at the protocol's length, so that the
  // one rule of resolve_request decides what the effort term steers (a metric at 1 is not named
  // and is held at what the caption gives; a metric at 0 is left to the model).
  // The length generated, as the validator defaults and rounds it (its rule, not a copy of it).
  const double steps = std::max(1, resolve_request(q, lim, norm).frames - 1);
  for (size_t g = 0; g < scenario.relative.size() && g < norm.regions.size(); ++g) {
    const auto [peak, collective] = scenario.relative[g];
    if (peak == 1.0 && collective == 1.0) continue;
    RegionTarget t;
    if (peak != 1.0) t.peak = peak * norm.peak[g];
    if (collective != 1.0) t.collective = collective * (norm.collective_per_frame[g] * steps);
    q.regions.push_back({norm.regions[g], t});
  }
  return q;
}

Modulation run_modulation(RunSampler& sampler, const ProtocolOptions& o) {
  const EffortNormaliser& norm = sampler.normaliser();
  auto scenarios = modulation_scenarios(norm.regions);
  std::vector<SampleRequest> requests;
  std::vector<size_t> owner;
  for (size_t k = 0; k < scenarios.size(); ++k)
    for (int seed = 0; seed < o.seeds; ++seed) {
      requests.push_back(
          resolve_request(modulation_request(scenarios[k], o, seed, norm, sampler.limits()), sampler.limits(), norm));
      owner.push_back(k);
    }
  std::vector<std::vector<EffortTable>> samples(scenarios.size());
  sample_all(sampler, requests, o.batch, "modulation",
             [&](size_t i, const SampleResult& r) { samples[owner[i]].push_back(r.measured); });
  return judge_modulation(scenarios, samples, norm.peak);
}

}  // namespace effort
