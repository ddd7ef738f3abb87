#pragma once
// The local launcher of `effort train --nproc N`: starts this machine's ranks as child processes
// of the same command with torchrun's variables set, prefixes every line they print with their
// rank, and ends the job with the first failure's exit status, stopping the other ranks after a
// grace period in which they can report the failure themselves.
#include <map>
#include <string>
#include <vector>

#include "framework/core/subprocess.h"
#include "framework/distributed/dist_settings.h"

namespace effort {

/// What to start on this machine.
struct LaunchPlan {
  std::vector<std::string> argv;  // each rank's command line; argv[0] is the program
  DistSettings settings;          // nproc, nnodes, node_rank, master, store
  int threads_per_rank = 1;
  std::map<std::string, std::string> env;  // extra variables for every rank
  double grace_s = 10;                     // after a rank fails, the others get this long
                                           // (at least the distributed timeout plus 10 s)
};

/// Starts the ranks and waits for all of them; returns 0 if every rank exits 0, else the first
/// failure's exit code (128 + signal for a signal).
int launch_ranks(LaunchPlan plan);

}  // namespace effort
