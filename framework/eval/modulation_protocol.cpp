#include "framework/eval/modulation_protocol.h"

#include <cstdio>
#include "framework/core/json.h"
#include "framework/eval/protocol_command.h"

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

namespace {

int run_modulation_command(const Args& args) {
  args.require("out");
  RunSampler sampler(args.require("run"), args.positional());
  ProtocolOptions o = protocol_options(args, sampler);
  Modulation m = run_modulation(sampler, o);
  write_protocol_result(args, "modulation", m.to_json());
  if (!args.has("json")) std::printf("%s", m.to_text().c_str());
  return 0;
}

}  // namespace

EFFORT_PROTOCOL_COMMAND(
    "modulation",
    "body-part modulation (paper IV-C): scenarios S0, S1, S2, S3A, S3B, S30 with stated pass "
    "criteria",
    "  Writes OUT/modulation.json.\n"
    "  --seeds N --steps N --frames N give a reduced version of the same protocol (defaults: the paper's).",
    sampling_protocol_flags(3), run_modulation_command);

}  // namespace effort
