#pragma once
// Elasticity: how much a region's effort moves with the scale asked of one target region, in
// size. For each region, the slope of log(effort) on log(scale) over every sample, with a fixed
// effect per seed (each seed is its own motion, so only its changes with the scale count). A
// region held exactly scores 0, one that follows the request exactly 1. Leakage is the mean
// |slope| of the other regions over the target's slope: unlike rank leakage, a region whose
// effort merely jitters scores near 0, not 0.336. Torch-free.
#include <cstdint>
#include <string>
#include <vector>

#include "framework/eval/consistency.h"

namespace effort {

/// The least-squares slope of y on x with one intercept per `group` value (0 when x does not
/// vary within any group).
double fixed_effects_slope(const std::vector<double>& x, const std::vector<double>& y, const std::vector<int>& group);

/// Two-sided permutation p-value of that slope against 0: x is shuffled within each group
/// `permutations` times (seeded), p = (1 + #{|slope*| >= |slope|}) / (1 + permutations).
double slope_permutation_p(const std::vector<double>& x, const std::vector<double>& y, const std::vector<int>& group,
                           int permutations, uint64_t seed);

/// One selectivity target's slopes: per region, log(peak) and log(collective) on log(scale).
struct TargetElasticity {
  size_t target_index = 0;
  std::vector<double> peak, collective;      // slope per region
  std::vector<double> peak_p, collective_p;  // permutation p per region
};

/// The slopes of one target's samples (scale = the target's scale, seed = the fixed effect).
TargetElasticity target_elasticity(size_t target_index, const std::vector<EvalSample>& samples, int permutations,
                                   uint64_t seed);

/// A ratio or slope with its bootstrap 95 % interval (percentiles over resamples).
struct Estimate {
  double value = 0, lo = 0, hi = 0;
};

/// The protocol's elasticity summary.
struct ElasticitySummary {
  Estimate target_peak, target_collective;  // mean slope of the targets (asked: 1)
  Estimate others_peak, others_collective;  // mean |slope| of the other regions
  Estimate leak_peak, leak_collective;      // others / target
  // Shares of slopes whose permutation test rejects 0 at p < 0.05: the targets', and the other
  // regions' (about 5 % where nothing leaks).
  double target_significant_peak_pct = 0, target_significant_collective_pct = 0;
  double others_significant_peak_pct = 0, others_significant_collective_pct = 0;
  int bootstrap = 0;
  Json to_json() const;
};

/// One target of the protocol: which prompt (the bootstrap's cluster) and its samples.
struct ElasticityInput {
  std::string prompt;
  size_t target_index = 0;
  const std::vector<EvalSample>* samples = nullptr;
};

/// Slopes of every target, the summary and its interval from `bootstrap` resamples of prompts and
/// seeds (each with replacement, a drawn seed standing for its motions in every target).
ElasticitySummary summarise_elasticity(const std::vector<ElasticityInput>& targets,
                                       std::vector<TargetElasticity>* per_target = nullptr, int bootstrap = 1000,
                                       int permutations = 999, uint64_t seed = 1);

}  // namespace effort
