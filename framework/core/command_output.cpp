#include "framework/core/command_output.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"

namespace effort {

bool CommandOutput::ok() const { return !timed_out && status >= 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0; }

std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  for (const auto& dir : split(path ? path : "/usr/bin:/bin", ':')) {
    if (dir.empty()) continue;
    const std::string p = dir + "/" + name;
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

CommandOutput run_for_output(const std::vector<std::string>& argv, double timeout_s) {
  if (argv.empty()) throw Error(ErrorCode::kInternal, "run", "no program to run");
  ChildSpec spec;
  spec.argv = argv;
  spec.argv[0] = find_program(argv[0]);
  if (spec.argv[0].empty()) throw Error(ErrorCode::kNotFound, argv[0], "is not on PATH");
  spec.env = environment();
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw Error(ErrorCode::kIo, argv[0], std::string("pipe: ") + std::strerror(errno));
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(out[0]), ::close(out[1]);
    throw Error(ErrorCode::kIo, argv[0], std::string("pipe: ") + std::strerror(errno));
  }
  spec.stdout_fd = out[1];
  spec.stderr_fd = err[1];
  // An ignored SIGCHLD (inherited across exec) lets the kernel reap the child behind waitpid's
  // back: the default action while this child runs.
  struct sigaction default_chld {
  }, before{};
  default_chld.sa_handler = SIG_DFL;
  sigemptyset(&default_chld.sa_mask);
  ::sigaction(SIGCHLD, &default_chld, &before);
  pid_t pid = -1;
  try {
    pid = spawn_child(spec);
  } catch (...) {
    for (int fd : {out[0], out[1], err[0], err[1]}) ::close(fd);
    ::sigaction(SIGCHLD, &before, nullptr);
    throw;
  }
  ::close(out[1]), ::close(err[1]);
  CommandOutput r;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open = 2;
  while (open > 0) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      r.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    if (::poll(fds, 2, static_cast<int>(left.count())) < 0) {
      if (errno == EINTR) continue;
      ::kill(pid, SIGKILL);  // no way to read it: not left to block the wait below
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[k]->append(buf, static_cast<size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open;
      }
    }
  }
  for (auto& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  int status = 0;
  pid_t got = -1;
  while ((got = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {}
  ::sigaction(SIGCHLD, &before, nullptr);
  if (got == pid) r.status = status;
  return r;
}

}  // namespace effort
