#pragma once
// Selectivity (beyond the paper): the consistency protocol scales every region at once, so a
// model that only speeds the whole body up passes it. Here one region is scaled 0.7 .. 1.3
// while every other stays at 1; per (prompt, target region), Spearman of the target's measured
// peak and collective against its scale, and the leakage: the mean |rho| of the other regions.
// Region-aware control means a high target rho and a low leakage.
#include <string>
#include <vector>

#include "framework/eval/consistency.h"
#include "framework/eval/elasticity.h"
#include "framework/motion/plausibility.h"

namespace effort {

/// One (prompt, target region) of the protocol.
struct SelectivityTarget {
  EvalPrompt prompt;
  std::string target;
  size_t target_index = 0;
  PromptConsistency by_region;  // every region's Spearman against the target's scale
  double leak_peak = 0, leak_collective = 0;
  // The leakage of regions whose effort ignores the scale: mean |rho| of independent orders over
  // as many points as the target's rho had (0.336 for 7 scales). Below it, rank leakage is noise.
  double leak_noise_floor = 0;
  // The same over the regions that do not ride on the target (see region_tree.h): what a purely
  // local change of the target would leave at 0 but for the representation's own coupling.
  // free_regions counts them (none for the root).
  double uncarried_peak = 0, uncarried_collective = 0;
  int free_regions = 0;
  // The target's seed-mean effort at the largest scale over that at the smallest (0 if that is 0),
  // beside what was asked (largest / smallest scale: 1.3 / 0.7 = 1.86).
  double gain_peak = 0, gain_collective = 0, requested_gain = 0;
  // How much the other regions moved in size rather than rank (a near-constant region's ranks are
  // noise, so its |rho| is not small): the mean |gain - 1| of the other regions, and of those not
  // riding on the target, beside the target's own gain - 1. Gains per region (0 where undefined).
  std::vector<double> region_gain_peak, region_gain_collective;
  double others_change_peak = 0, others_change_collective = 0, uncarried_change_peak = 0,
         uncarried_change_collective = 0;
};

struct Selectivity {
  std::vector<SelectivityTarget> targets;
  double target_peak_rho = 0, target_collective_rho = 0;              // means over targets
  double leak_peak = 0, leak_collective = 0;                          // means over targets
  double leak_noise_floor = 0;                                        // mean over targets
  double uncarried_peak = 0, uncarried_collective = 0;                // means over targets with free regions
  double controlled_peak_pct = 0, controlled_collective_pct = 0;      // targets with p < 0.05, rho > 0.5
  double gain_peak = 0, gain_collective = 0, requested_gain = 0;      // means over targets
  double others_change_peak = 0, others_change_collective = 0;        // means over targets
  double uncarried_change_peak = 0, uncarried_change_collective = 0;  // means over targets with free regions
  // The headline: slopes of log(effort) on log(scale) with seed fixed effects, leakage as the
  // others' mean |slope| over the target's, with bootstrap intervals over prompts and seeds.
  ElasticitySummary elasticity;
  std::vector<TargetElasticity> slopes;  // per target, in `targets` order
  // The mean plausibility of every motion the protocol measured (what its control costs).
  Plausibility plausibility;
  bool has_plausibility = false;
  Json to_json() const;
};

/// The statistics of one target's samples (scale = the target's scale). `carried[g]`: region g
/// rides on the target (empty: none does).
SelectivityTarget selectivity_target(const EvalPrompt& prompt, size_t target_index,
                                     const std::vector<EvalSample>& samples, const std::vector<bool>& carried = {});

/// Means and shares over every target, and the elasticity (`bootstrap` resamples).
Selectivity summarise_selectivity(std::vector<SelectivityTarget> targets, int bootstrap = 1000);

}  // namespace effort
