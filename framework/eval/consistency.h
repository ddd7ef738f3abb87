#pragma once
// Metric-to-motion consistency (paper IV-B and S2-B2/B3): every region's effort scaled together
// by 0.7 .. 1.3, several seeds per scale; per (prompt, region), Spearman of the scale against
// the measured peak and collective; per prompt, Spearman of the scale against the Laban
// descriptors. A pair counts as controlled when p < 0.05 and rho > 0.5.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/eval/laban.h"
#include "framework/eval/spearman.h"
#include "framework/motion/effort_metrics.h"

namespace effort {

/// One prompt of the protocol and the category it stands in.
struct EvalPrompt {
  std::string text, category;
};

/// Reads {category: [prompt, ...], ...}; an Error names the file on a malformed one.
std::vector<EvalPrompt> load_eval_prompts(const std::string& path);

/// What one generated motion measured.
struct EvalSample {
  double scale = 1;
  int seed = 0;
  EffortTable effort;
  LabanEffort laban;
};

/// The results of one prompt.
struct PromptConsistency {
  EvalPrompt prompt;
  std::vector<std::string> regions;
  std::vector<Spearman> peak, collective;          // per region, over the seed-averaged points
  std::vector<Spearman> peak_all, collective_all;  // per region, over every sample
  Spearman weight, time, flow;                     // Laban, over the seed-averaged points
  std::vector<EvalSample> samples;
};

struct Consistency {
  std::vector<PromptConsistency> prompts;
  double peak_pct = 0, collective_pct = 0, peak_pct_all = 0, collective_pct_all = 0;
  double weight_pct = 0, time_pct = 0, flow_pct = 0;
  Json to_json() const;
};

/// p < 0.05 and rho > 0.5.
bool controlled(const Spearman& s);
/// {"rho":..,"p":..,"n":..,"exact":..,"controlled":..}
Json spearman_json(const Spearman& s);

/// Per distinct scale (ascending): the scale and the mean of `value` over that scale's samples.
std::vector<std::pair<double, double>> seed_means(const std::vector<EvalSample>& samples,
                                                  const std::function<double(const EvalSample&)>& value);

/// The statistics of one prompt's samples (any number of scales and seeds).
PromptConsistency prompt_consistency(const EvalPrompt& prompt, const std::vector<EvalSample>& samples);

/// Shares of controlled pairs over all prompts.
Consistency summarise(std::vector<PromptConsistency> prompts);

}  // namespace effort
