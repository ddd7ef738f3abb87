#pragma once
// Runs the body-part modulation scenarios on a trained run.
#include "framework/eval/consistency_protocol.h"
#include "framework/eval/modulation.h"

namespace effort {

Modulation run_modulation(RunSampler& sampler, const ProtocolOptions& options);

}  // namespace effort
