#pragma once
// Runs the effort-MAE protocol on a trained run over a split of its dataset.
#include <optional>
#include <string>

#include "framework/eval/effort_mae.h"
#include "framework/sampling/run_sampler.h"

namespace effort {

struct EffortMaeOptions {
  std::string split = "test";
  bool augmented = true;  // the paper augments its test split too
  std::string data_root;  // "": the run's data.root
  int limit = 0;          // clips, evenly spaced over the split; 0: all
  int seeds = 1;          // generated motions per clip and way of asking
  int steps = 50;
  int batch = 8;
  std::optional<double> effort_guidance, effort_term;  // unset: the run's
};

EffortMae run_effort_mae(RunSampler& sampler, const EffortMaeOptions& options);

}  // namespace effort
