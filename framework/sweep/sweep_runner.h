#pragma once
// Runs an expanded sweep: every point trained by a child `effort train` into DIR/NAME/ (its
// resolved config saved there as point.yaml), up to `jobs` at once with the cores shared
// between them; finished points are skipped and interrupted ones resumed; a failed point is
// reported and the others go on. Each finished point can then be evaluated by child
// `effort eval PROTOCOL` jobs. DIR/sweep.json records every point after every change.
#include <map>
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/sweep/sweep.h"

namespace effort {

struct SweepOptions {
  std::string run_dir;
  std::string program;                                        // the effort executable the jobs run
  int jobs = 1;                                               // points trained (or evaluated) at once
  int nproc = 1;                                              // ranks per training job (`effort train --nproc`)
  int cores = 0;                                              // shared between the jobs; 0: this machine's
  std::vector<std::string> only;                              // point names; empty: all
  std::vector<std::string> evals;                             // protocols run on every finished point
  std::map<std::string, std::vector<std::string>> eval_args;  // per protocol, extra flags (e.g. --seeds 1)
  double status_every_s = 60;                                 // a line on the running jobs this often
};

/// What became of one point.
struct PointOutcome {
  std::string name, overrides;
  std::string status = "not run";            // finished, already finished, failed, interrupted, not run
  std::string stage;                         // the last stage that logged a step (vae, denoiser)
  long steps = 0;                            // that stage's last logged step
  double best_val = -1;                      // the denoiser's best validation loss (-1: none yet)
  double wall_s = 0;                         // training time over every sweep invocation
  std::string error;                         // why it failed
  std::map<std::string, std::string> evals;  // protocol -> done | failed: why | not run
  bool selected = true;                      // false: left out by --only, kept as recorded
};

struct SweepSummary {
  std::vector<PointOutcome> points;
  bool interrupted = false;
  int failures() const;  // of the selected points
  /// point, status, steps, best validation loss, wall time, evaluations.
  std::string table() const;
  Json to_json(const std::string& sweep_name) const;
};

/// Runs the points of `runs` (all validated by expand_sweep) as `options` says.
SweepSummary run_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs, const SweepOptions& options);

/// The output file of `protocol` for the run in `point_dir`: point_dir/eval/PROTOCOL.json.
std::string eval_output(const std::string& point_dir, const std::string& protocol);

}  // namespace effort
