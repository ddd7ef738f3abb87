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
  // > 1: that many motions per request (sampling seeds), pooled into one set scored whole in
  // every repeat (a larger sample of the model), instead of one seed per repeat.
  int samples_per_request = 1;
  int steps = 50, batch = 8;
  // false: `steps` is the protocol's default, taken down to a run's most where it takes fewer (a
  // distilled student's few); true: asked for, and a run that cannot take it is an error.
  bool steps_given = true;
  // What each clip's motion is asked for: "own-effort" (its caption, length and measured effort:
  // effort-mae's requests, every region named), "one-region" (its caption and length, one region
  // at x0.7 or x1.3 in turn: selectivity's requests) or "caption" (caption and length only).
  std::string requests = "own-effort";
  // One generated row per value; empty: 0 and 1 where the requests name regions (the term steers
  // nothing else), the run's own value for "caption".
  std::vector<double> effort_terms;
  std::optional<double> effort_guidance;
  // The floor: `floor_draws` independent samples of the originals of `floor_split` ("" or 0: none).
  std::string floor_split = "val";
  int floor_draws = 20;
  int mm_captions = 100, mm_samples = 10;  // MultiModality: motions per caption for that many captions
  uint64_t seed = 1;
};

StandardEval run_standard(RunSampler& sampler, EvaluatorRun& evaluator, const StandardOptions& options);

/// An Error unless `floor_split` ("" for none) lies apart from `split`; a warning for a floor
/// from all (it holds the scored clips) or from train (the evaluator's own training clips).
void check_floor_split(const std::string& split, const std::string& floor_split);

/// Several training seeds of one recipe: each run's rows (named "RUN: row"), then for every
/// generated row an aggregate over the runs (`training_seeds`, a Student-t 95 % interval over
/// the runs' means). The real rows and the floor are the first run's (the runs share their data).
StandardEval run_standard_runs(const std::vector<std::string>& runs, const std::vector<std::string>& overrides,
                               EvaluatorRun& evaluator, const StandardOptions& options);

/// The same table for a folder of any system's motions (motion_folder.h) instead of a run: the
/// real clips of the evaluator's data (or options.data_root), the floor, and one row for the
/// folder (named after it), each motion scored against its own caption.
StandardEval run_standard_motions(EvaluatorRun& evaluator, const std::string& motions_dir,
                                  const StandardOptions& options);

}  // namespace effort
