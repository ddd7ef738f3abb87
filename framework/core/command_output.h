#pragma once
// Running an outside tool (a scheduler's sbatch, squeue, scontrol) and reading what it printed:
// no shell, a time limit, stdout and stderr apart.
#include <string>
#include <vector>

namespace effort {

struct CommandOutput {
  int status = -1;  // as waitpid gives it (describe_exit, exit_code_of); -1: it could not be waited for
  std::string out, err;
  bool timed_out = false;
  bool ok() const;  // exited with 0 in time
};

/// The path of `name` on PATH ("" if none is executable); a name with a '/' is itself.
std::string find_program(const std::string& name);

/// Runs `argv` (argv[0] found on PATH) with this process's environment, and waits at
/// most `timeout_s` (then SIGKILL, timed_out set). A program that is not on PATH is an Error.
CommandOutput run_for_output(const std::vector<std::string>& argv, double timeout_s = 60);

}  // namespace effort
