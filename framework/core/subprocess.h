#pragma once
// Starting child processes of our own program (the distributed launcher's ranks, a sweep's
// training and evaluation jobs) without a shell, and describing how they ended.
#include <signal.h>
#include <sys/types.h>

#include <chrono>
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

/// The one way the project watches its children (the distributed launcher's ranks, a sweep's
/// jobs): while it lives, SIGINT, SIGTERM and SIGHUP are caught (stop_signal() says which came)
/// and SIGCHLD is at its default, so that an ignored SIGCHLD inherited across exec cannot make the
/// kernel reap children behind waitpid's back; children are reaped without blocking; a stop is
/// SIGTERM, then SIGKILL to whatever still runs `grace` later. Its destructor stops and reaps every
/// child still running and restores the signal handlers. One at a time per process.
class ChildSupervisor {
 public:
  struct Ended {
    pid_t pid;
    int status;  // as waitpid gives it; a child that vanished counts as "exited with status 1"
  };
  explicit ChildSupervisor(std::chrono::duration<double> grace);
  ~ChildSupervisor();
  ChildSupervisor(const ChildSupervisor&) = delete;
  ChildSupervisor& operator=(const ChildSupervisor&) = delete;

  /// Starts `spec` (spawn_child) and watches it.
  pid_t start(const ChildSpec& spec);
  /// The children that ended since the last call; sends the SIGKILL of a stop whose grace has run out.
  std::vector<Ended> reap();
  /// Whether `pid` has ended, asked without reaping it (reap() still reports it).
  bool has_ended(pid_t pid) const;
  /// SIGTERM to `pid` now (and SIGKILL after the grace if it still runs), or to every child.
  void stop(pid_t pid);
  void stop_all();
  /// stop_all(), then waits until every child has ended (at most the grace and 5 s more; a child
  /// that survives its SIGKILL that long is named and given up on).
  void stop_and_wait();
  size_t running() const { return children_.size(); }
  /// The stop signal this process got while the supervisor lived (0: none).
  int stop_signal() const;

 private:
  std::chrono::duration<double> grace_;
  std::map<pid_t, std::chrono::steady_clock::time_point>
      children_;  // running child -> when its SIGKILL is due (max: not stopping)
  struct sigaction old_int_ {
  }, old_term_{}, old_hup_{}, old_chld_{};
};

/// "exited with status 3", "was killed by signal 9 (Killed)".
std::string describe_exit(int wait_status);
/// The shell's convention: the exit status, or 128 + the signal.
int exit_code_of(int wait_status);

/// The path of the running program (/proc/self/exe).
std::string current_executable();

/// This process's environment as a map.
std::map<std::string, std::string> environment();

}  // namespace effort
