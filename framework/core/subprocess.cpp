#include "framework/core/subprocess.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/log.h"

extern char** environ;

namespace effort {

pid_t spawn_child(const ChildSpec& spec) {
  if (spec.argv.empty()) throw Error(ErrorCode::kInvalidArgument, "spawn", "no program to start");
  // Everything the child needs is built before fork: between fork and exec it only calls
  // async-signal-safe functions.
  std::vector<std::string> env_strings;
  for (const auto& [k, v] : spec.env) env_strings.push_back(k + "=" + v);
  std::vector<std::string> argv_copy = spec.argv;
  std::vector<char*> envp, args;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  for (auto& a : argv_copy) args.push_back(a.data());
  args.push_back(nullptr);
  const pid_t parent = ::getpid();
  // Signals are blocked across the fork: a stop sent to a child before it has reset its handlers
  // would otherwise run the parent's handler in the child and be lost; blocked, it waits until
  // the child unblocks it with the default actions in place.
  sigset_t all, before;
  sigfillset(&all);
  ::pthread_sigmask(SIG_SETMASK, &all, &before);
  pid_t pid = ::fork();
  if (pid != 0) ::pthread_sigmask(SIG_SETMASK, &before, nullptr);
  if (pid < 0) throw Error(ErrorCode::kIo, spec.argv[0], std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(1);
    if (spec.stdout_fd >= 0) ::dup2(spec.stdout_fd, STDOUT_FILENO);
    if (spec.stderr_fd >= 0) ::dup2(spec.stderr_fd, STDERR_FILENO);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::signal(SIGHUP, SIG_DFL);
    ::signal(SIGCHLD, SIG_DFL);
    // The mask survives exec: a job must be stoppable whatever its parent blocked.
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::execve(args[0], args.data(), envp.data());
    const char msg[] = "cannot execute the child's program\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
    ::_exit(127);
  }
  return pid;
}

namespace {
volatile sig_atomic_t g_stop_signal = 0;
volatile sig_atomic_t g_supervisors = 0;
void on_stop_signal(int sig) { g_stop_signal = sig; }
constexpr auto kNotStopping = std::chrono::steady_clock::time_point::max();
}  // namespace

ChildSupervisor::ChildSupervisor(std::chrono::duration<double> grace) : grace_(grace) {
  if (g_supervisors != 0)
    throw Error(ErrorCode::kInternal, "ChildSupervisor", "only one may live at a time in a process");
  g_supervisors = 1;
  g_stop_signal = 0;
  struct sigaction sa {
  }, dfl{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
  sigaction(SIGHUP, &sa, &old_hup_);
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(SIGCHLD, &dfl, &old_chld_);
}

ChildSupervisor::~ChildSupervisor() {
  stop_and_wait();
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  sigaction(SIGHUP, &old_hup_, nullptr);
  sigaction(SIGCHLD, &old_chld_, nullptr);
  g_stop_signal = 0;
  g_supervisors = 0;
}

pid_t ChildSupervisor::start(const ChildSpec& spec) {
  const pid_t pid = spawn_child(spec);
  children_[pid] = kNotStopping;
  return pid;
}

std::vector<ChildSupervisor::Ended> ChildSupervisor::reap() {
  std::vector<Ended> out;
  const auto now = std::chrono::steady_clock::now();
  for (auto it = children_.begin(); it != children_.end();) {
    int st = 0;
    const pid_t got = ::waitpid(it->first, &st, WNOHANG);
    if (got == it->first || (got < 0 && errno != EINTR)) {
      out.push_back({it->first, got < 0 ? 1 << 8 : st});
      it = children_.erase(it);
      continue;
    }
    if (it->second != kNotStopping && now >= it->second) {
      ::kill(it->first, SIGKILL);
      it->second = kNotStopping;  // sent once; the next reap collects it
    }
    ++it;
  }
  return out;
}

bool ChildSupervisor::has_ended(pid_t pid) const {
  siginfo_t info{};
  return ::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid;
}

void ChildSupervisor::stop(pid_t pid) {
  auto it = children_.find(pid);
  if (it == children_.end()) return;
  ::kill(pid, SIGTERM);
  if (it->second == kNotStopping)
    it->second =
        std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(grace_);
}

void ChildSupervisor::stop_all() {
  for (const auto& [pid, due] : children_) stop(pid);
}

void ChildSupervisor::stop_and_wait() {
  stop_all();
  // A child past its SIGKILL that still has not ended (stuck in the kernel) is given up on after
  // a bounded wait rather than waited for forever.
  const auto give_up = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(grace_) +
                       std::chrono::seconds(5);
  while (!children_.empty() && std::chrono::steady_clock::now() < give_up) {
    reap();
    if (!children_.empty()) ::usleep(20 * 1000);
  }
  for (const auto& [pid, due] : children_) {
    ::kill(pid, SIGKILL);
    log::warn("child ", pid, " did not end after SIGKILL; left behind");
  }
  children_.clear();
}

int ChildSupervisor::stop_signal() const { return g_stop_signal; }

std::string describe_exit(int status) {
  if (WIFSIGNALED(status))
    return "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "exited with status " + std::to_string(WEXITSTATUS(status));
}

int exit_code_of(int status) { return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status); }

std::string current_executable() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error(ErrorCode::kIo, "/proc/self/exe", "cannot find the running program: " + ec.message());
  return p.string();
}

std::map<std::string, std::string> environment() {
  std::map<std::string, std::string> env;
  for (char** e = environ; e && *e; ++e) {
    std::string kv = *e;
    auto eq = kv.find('=');
    if (eq != std::string::npos) env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return env;
}

}  // namespace effort
