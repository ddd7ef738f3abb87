#include "framework/eval/modulation_protocol.h"

#include "framework/eval/sampling_protocol.h"

namespace effort {

Modulation run_modulation(RunSampler& sampler, const ProtocolOptions& o) {
  const EffortNormaliser& norm = sampler.normaliser();
  auto scenarios = modulation_scenarios(norm.regions);
  std::vector<SampleRequest> requests;
  std::vector<size_t> owner;
  for (size_t k = 0; k < scenarios.size(); ++k)
    for (int seed = 0; seed < o.seeds; ++seed) {
      SampleRequest r = resolve_request(protocol_request(scenarios[k].prompt, o, seed), sampler.limits(), norm);
      // The scenario's relative (peak, collective) per region is the model's effort input itself.
      for (size_t g = 0; g < scenarios[k].relative.size(); ++g) {
        r.effort[2 * g] = static_cast<float>(scenarios[k].relative[g].first);
        r.effort[2 * g + 1] = static_cast<float>(scenarios[k].relative[g].second);
        // Under the effort term a scenario names what it moves off typical, except a region held
        // at 0, which the term leaves to the model (framework/motion/effort_request.h); the rest
        // is held at what the caption gives.
        r.steered[2 * g] = scenarios[k].relative[g].first != 1.0 && scenarios[k].relative[g].first > 0;
        r.steered[2 * g + 1] = scenarios[k].relative[g].second != 1.0 && scenarios[k].relative[g].second > 0;
      }
      requests.push_back(r);
      owner.push_back(k);
    }
  std::vector<std::vector<EffortTable>> samples(scenarios.size());
  sample_all(sampler, requests, o.batch, "modulation", [&](size_t i, const SampleResult& r) { samples[owner[i]].push_back(r.measured); });
  return judge_modulation(scenarios, samples, norm.peak);
}

}  // namespace effort
