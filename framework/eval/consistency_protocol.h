#pragma once
// Runs the metric-to-motion consistency protocol on a trained run: every prompt at every scale
// and seed, sampled through the run's one sampler in batches, measured, and summarised.
#include <vector>

#include "framework/eval/consistency.h"
#include "framework/train/run_sampler.h"

namespace effort {

struct ProtocolOptions {
  int seeds = 3;
  int steps = 50;  // DDIM steps (the paper's 50)
  int frames = 120;
  int batch = 8;   // requests sampled together (results do not depend on it)
  std::vector<double> scales = {0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3};
};

/// The protocol with the run's guidance weight; shows progress on long runs.
Consistency run_consistency(RunSampler& sampler, const std::vector<EvalPrompt>& prompts, const ProtocolOptions& options);

}  // namespace effort
