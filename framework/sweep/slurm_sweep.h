#pragma once
// `effort sweep --launcher slurm`: the same sweep file and run folder as the local launcher, the
// jobs on a Slurm cluster. The points that need training go in as one job array (each task
// `srun effort train` of its point, --resume auto; a point spanning --nodes-per-point machines
// gets its ranks from Slurm's variables), each point's evaluations as jobs that depend on its
// training. DIR/sweep.json records every job id; run again, the command reports on the jobs still
// queued or running, resubmits the failed or cancelled points (which resume from their last
// checkpoint) and skips the finished ones. It waits with progress unless --detach; on Ctrl-C it
// asks whether to scancel the sweep's jobs (or does with --cancel).
#include <string>
#include <vector>

#include "framework/sweep/sweep_runner.h"

namespace effort {

SweepSummary run_slurm_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs, const SweepOptions& o);

}  // namespace effort
