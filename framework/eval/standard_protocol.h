#pragma once
// `effort eval standard`: a trained run's motions for the test clips' captions and lengths,
// scored by a trained evaluator beside the real clips and the VAE's reconstructions of them.
#include <optional>
#include <string>
#include <vector>

#include "framework/eval/evaluator_run.h"
#include "framework/eval/standard.h"
#include "framework/sampling/run_sampler.h"

namespace effort {

struct StandardOptions {
  std::string split = "test";
  bool augmented = false;  // originals only: the evaluator knows real motion
  std::string data_root;   // "": the run's data.root
  int limit = 0;           // clips, evenly spaced over the split; 0: all
  int repeats = 20;        // T2M's replications; repeat r scores the motions of sampling seed r mod seeds
  int seeds = 0;           // motions generated per clip; 0: as many as repeats
  int steps = 50, batch = 8;
  // What each clip's motion is asked for: "own-effort" (its caption, length and measured effort:
  // effort-mae's requests, every region named), "one-region" (its caption and length, one region
  // at x0.7 or x1.3 in turn: selectivity's requests) or "caption" (caption and length only).
  std::string requests = "own-effort";
  // One generated row per value; empty: 0 and 1 where the requests name regions (the term steers
  // nothing else), the run's own value for "caption".
  std::vector<double> effort_terms;
  std::optional<double> effort_guidance;
  int mm_captions = 100, mm_samples = 10;  // MultiModality: motions per caption for that many captions
  uint64_t seed = 1;
};

StandardEval run_standard(RunSampler& sampler, EvaluatorRun& evaluator, const StandardOptions& options);

}  // namespace effort
