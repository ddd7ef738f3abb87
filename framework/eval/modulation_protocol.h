#pragma once
// Runs the body-part modulation scenarios on a trained run.
#include "framework/eval/consistency_protocol.h"
#include "framework/eval/modulation.h"

namespace effort {

/// The request of one scenario and seed: each metric off typical named by the absolute value it
/// means (so resolve_request's one steering rule applies), the rest left to the overall scale.
EffortRequest modulation_request(const Scenario& scenario, const ProtocolOptions& options, int seed,
                                 const EffortNormaliser& norm, const RequestLimits& limits);

Modulation run_modulation(RunSampler& sampler, const ProtocolOptions& options);

}  // namespace effort
