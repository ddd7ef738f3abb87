#pragma once
// `effort eval edit` (issue 25): test clips edited one region at a time through the run's
// sampler; the result and its goals are framework/eval/edit_eval.h's.
#include <optional>
#include <string>
#include <vector>

#include "framework/eval/edit_eval.h"
#include "framework/sampling/run_sampler.h"

namespace effort {

struct EditEvalOptions {
  std::string split = "test", data_root;
  int limit = 20;                    // clips, evenly spaced over the split (0: all)
  std::vector<std::string> regions;  // edited one at a time; empty: every region
  double scale = 1.5;
  EditOptions edit{0.5, true};
  int steps = 50;
  std::optional<double> effort_term;  // unset: the run's
  int seeds = 1;
};

EditEval run_edit_eval(RunSampler& sampler, const EditEvalOptions& o);

}  // namespace effort
