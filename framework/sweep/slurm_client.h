#pragma once
// Slurm's client commands as the sweep uses them: submit a batch script, ask what became of jobs,
// cancel them. Every refusal is an Error quoting Slurm's own message.
#include <map>
#include <string>
#include <vector>

namespace effort {

/// One job's state as Slurm tells it ("" when it no longer knows the job).
struct SlurmJobState {
  std::string state;   // PENDING, RUNNING, COMPLETED, FAILED, CANCELLED, TIMEOUT, NODE_FAIL, ...
  std::string reason;  // why a pending job waits (squeue's %r)
  int exit_code = -1;  // where Slurm reports one (scontrol's or sacct's ExitCode)
  /// Queued or running (or between the two): not to be submitted again.
  bool active() const;
};

/// sbatch, squeue, scontrol, scancel (and sacct where accounting is configured) on PATH.
class SlurmClient {
 public:
  /// An Error naming the command that is not on PATH.
  SlurmClient();
  /// An Error when `partition` is not one of the cluster's, naming those there are.
  void check_partition(const std::string& partition) const;
  /// `sbatch --parsable ARGS SCRIPT`: the job id; a refused submission is an Error with Slurm's words.
  std::string submit(const std::vector<std::string>& args, const std::string& script) const;
  /// What Slurm knows of each id (a job, or an array task ARRAY_INDEX): squeue for the queued and
  /// running ones, then scontrol for those that ended lately, then sacct; an id none of them
  /// knows is absent. A scheduler that does not answer is an Error (kUnavailable), never "ended".
  std::map<std::string, SlurmJobState> states(const std::vector<std::string>& ids) const;
  void cancel(const std::vector<std::string>& ids) const;

 private:
  bool accounting_ = false;
};

}  // namespace effort
