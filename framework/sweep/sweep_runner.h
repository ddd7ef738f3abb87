#pragma once
// Runs an expanded sweep: every point trained by `effort train` (a child process, or a Slurm job
// with --launcher slurm: framework/sweep/slurm_sweep.h) into DIR/NAME/ (its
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

/// How `--launcher slurm` submits (framework/sweep/slurm_sweep.h).
struct SlurmOptions {
  std::string partition, time;  // sbatch --partition and --time; "" = the cluster's defaults
  int cpus = 1;                 // --cpus-per-task, and each rank's torch threads
  int nodes_per_point = 1;      // --nodes of a point's training: its ranks from SLURM_PROCID under srun
  bool detach = false;          // submit and return, instead of waiting with progress
  bool cancel = false;          // on Ctrl-C, scancel the sweep's jobs without asking
};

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
  std::string launcher = "local";                             // local (child processes) | slurm
  SlurmOptions slurm;
};

/// The command line of one point's evaluation by `protocol` with `threads` threads, writing
/// under DIR/eval: the one both launchers (local and Slurm) run.
std::vector<std::string> eval_command(const SweepOptions& o, const std::string& dir, const std::string& protocol,
                                      int threads);

/// What became of one point.
struct PointOutcome {
  std::string name, overrides;
  // finished, already finished, failed, interrupted, not run; under Slurm also queued, running, cancelled
  std::string status = "not run";
  std::string stage;                             // the last stage that logged a step (vae, denoiser)
  long steps = 0;                                // that stage's last logged step
  double best_val = -1;                          // the denoiser's best validation loss (-1: none yet)
  double wall_s = 0;                             // training time over every sweep invocation
  std::string error;                             // why it failed
  std::map<std::string, std::string> evals;      // protocol -> done | failed: why | not run
  std::string job;                               // under Slurm: the training's job id (ARRAY_TASK)
  std::map<std::string, std::string> eval_jobs;  // under Slurm: protocol -> job id
  bool selected = true;                          // false: left out by --only, kept as recorded
};

struct SweepSummary {
  std::vector<PointOutcome> points;
  bool interrupted = false;
  int failures() const;  // failed or cancelled points and failed evaluations, of the selected points
  /// Selected points still queued or running in a scheduler (a detached or interrupted Slurm sweep).
  int pending() const;
  /// point, status, steps, best validation loss, wall time, evaluations.
  std::string table() const;
  Json to_json(const std::string& sweep_name) const;
};

/// Runs the points of `runs` (all validated by expand_sweep) as `options` says, by its launcher.
SweepSummary run_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs, const SweepOptions& options);

/// The output file of `protocol` for the run in `point_dir`: point_dir/eval/PROTOCOL.json.
std::string eval_output(const std::string& point_dir, const std::string& protocol);

}  // namespace effort
