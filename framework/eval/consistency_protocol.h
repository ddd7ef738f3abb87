#pragma once
// Runs the metric-to-motion consistency protocol on a trained run: every prompt at every scale
// and seed, sampled through the run's one sampler in batches, measured, and summarised.
#include <vector>

#include "framework/eval/consistency.h"
#include "framework/eval/sampling_protocol.h"

namespace effort {

/// The protocol with the run's guidance weight; shows progress on long runs.
Consistency run_consistency(RunSampler& sampler, const std::vector<EvalPrompt>& prompts,
                            const ProtocolOptions& options);

}  // namespace effort
