#pragma once
// Starting child processes of our own program (the distributed launcher's ranks, a sweep's
// training and evaluation jobs) without a shell, and describing how they ended.
#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

namespace effort {

/// What to start: argv[0] is the program's path; `env` is the child's whole environment.
struct ChildSpec {
  std::vector<std::string> argv;
  std::map<std::string, std::string> env;
  int stdout_fd = -1, stderr_fd = -1;  // dup2'ed onto the child's 1 and 2 when >= 0
};

/// Forks and executes `spec`; the child gets SIGTERM if this process dies, so no job outlives
/// its parent. Throws an Error when fork fails; a program that cannot be executed exits 127.
pid_t spawn_child(const ChildSpec& spec);

/// "exited with status 3", "was killed by signal 9 (Killed)".
std::string describe_exit(int wait_status);
/// The shell's convention: the exit status, or 128 + the signal.
int exit_code_of(int wait_status);

/// The path of the running program (/proc/self/exe).
std::string current_executable();

/// This process's environment as a map.
std::map<std::string, std::string> environment();

}  // namespace effort
