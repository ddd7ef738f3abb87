#pragma once
// Runs the selectivity protocol on a trained run: every prompt, every target region, every
// scale and seed, the other regions at their typical effort.
#include <vector>

#include "framework/eval/consistency_protocol.h"
#include "framework/eval/selectivity.h"

namespace effort {

Selectivity run_selectivity(RunSampler& sampler, const std::vector<EvalPrompt>& prompts,
                            const ProtocolOptions& options);

}  // namespace effort
