#pragma once
// Where a rank finds its peers. torchrun's conventions (RANK, WORLD_SIZE, LOCAL_RANK,
// LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT), so that a process started by any launcher that
// sets them joins; an experiment's `distributed:` block and command-line flags choose the rest.
// Precedence: the block < the environment < flags.
#include <map>
#include <string>

#include "framework/core/config.h"

namespace effort {

/// One rank's view of the job it belongs to.
struct DistSettings {
  int rank = 0, world_size = 1, local_rank = 0, local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 0;          // 0: not given
  std::string store = "tcp";    // tcp (TCPStore hosted by rank 0) | file (FileStore, one machine)
  std::string store_file;       // the FileStore's path
  std::string store_port_file;  // rank 0 of our launcher hosts the TCPStore on a port the OS picks and writes it here
  double timeout_s = 60;        // a peer silent this long is an error, never a hang
  double bucket_mb = 25;        // gradient all-reduce bucket size
  int nproc = 1, nnodes = 1, node_rank = 0;  // what a launcher starts
  bool rank_process = false;                 // RANK is set: this process is a rank, never a launcher
  bool announce = true;                      // log the rendezvous (the conformance kit's ranks do not)

  bool distributed() const { return world_size > 1; }
  bool launcher() const { return !rank_process && (nproc > 1 || nnodes > 1); }
  std::string master() const { return master_addr + ":" + std::to_string(master_port); }
  /// Checks ranges and combinations; an Error naming the variable or flag otherwise.
  void validate() const;
};

/// Reads the `distributed:` block of a validated experiment, then `env` (torchrun's variables;
/// RANK present means "this process is a rank"; without RANK, a task of a Slurm job step is a
/// rank by SLURM_PROCID, SLURM_STEP_NUM_TASKS, SLURM_LOCALID, its master the step's first host
/// unless MASTER_ADDR is set, on port 20000 + job id % 10000 unless MASTER_PORT is), then `flags` (nproc, nnodes,
/// node-rank, master, store, store-file, dist-timeout).
DistSettings resolve_dist_settings(const Config& config, const std::map<std::string, std::string>& env,
                                   const std::map<std::string, std::string>& flags);

/// The first host of a Slurm host list ("node[1-2],gpu7" -> "node1"): where rank 0 of a step runs.
std::string first_slurm_host(const std::string& list);
/// How many tasks Slurm's SLURM_STEP_TASKS_PER_NODE ("2(x3),1") puts on node `node`.
int slurm_tasks_on_node(const std::string& tasks_per_node, int node);

/// "host:port" -> (host, port), with an Error naming `what` on a malformed value.
std::pair<std::string, int> parse_host_port(const std::string& text, const std::string& what);

}  // namespace effort
