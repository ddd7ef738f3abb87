#pragma once
// What `effort train` and `effort distill` share: the distributed flags, and running a training
// body on one process, as one rank of a job another launcher started, or as the launcher of
// --nproc ranks of this binary running the same command.
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "framework/core/command_args.h"
#include "framework/core/config.h"
#include "framework/train/train_sync.h"

namespace effort::cli {

/// The flags of a ranked command besides its own: nproc, nnodes, node-rank, master, store,
/// store-file, dist-timeout and threads.
std::set<std::string> ranked_flags(std::set<std::string> own);

/// Runs `body` with this process's TrainSync: launches the ranks (each `effort COMMAND argv...`)
/// when the flags ask for several, else sets the torch threads and runs it here, joining a job
/// as the rank the environment names. `config` gives the `distributed:` block and train.threads.
int run_ranked(const std::string& command, const std::vector<std::string>& argv, const Args& args, const Config& config,
               const std::function<void(TrainSync&)>& body);

/// The usage lines of the distributed flags.
extern const char* const kRankedUsage;

}  // namespace effort::cli
