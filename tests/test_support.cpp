#include "tests/test_support.h"

#include <sstream>

#include <gtest/gtest.h>

#include "framework/core/malloc_tuning.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

namespace effort::test {

namespace {
// The test binaries train small models too: same malloc settings as the effort binary.
[[maybe_unused]] const bool kMallocTuned = (keep_tensor_memory_in_process(), true);

// Tests share nothing outside their own folders, and CTest runs each test in a process of its
// own: this process (and every effort command it starts) gets its own cache folder, so one test's
// BLAS kernel choice cannot change another's bit-identity; and one torch thread unless a test
// says otherwise, so `ctest -j2` on 2 cores does not oversubscribe them.
TempDir& own_cache() {
  static TempDir d;
  return d;
}
[[maybe_unused]] const bool kIsolated = [] {
  setenv("XDG_CACHE_HOME", own_cache().path().c_str(), 1);
  setenv("EFFORT_TORCH_THREADS", "1", 0);
  // The effort commands a test starts read the shared data the tests were configured with.
  setenv("EFFORT_SHARED", EFFORT_SHARED_DIR, 0);
  return true;
}();
}  // namespace

CaptureStderr::CaptureStderr() {
  std::fflush(stderr);
  saved_ = ::dup(2);
  const int fd = ::open((dir_ / "stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ::dup2(fd, 2);
  ::close(fd);
}

CaptureStderr::~CaptureStderr() {
  std::fflush(stderr);
  ::dup2(saved_, 2);
  ::close(saved_);
}

std::string CaptureStderr::text() const {
  std::fflush(stderr);
  std::ifstream in(dir_ / "stderr.txt", std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

int run_cli(const std::string& args, std::string* output) {
  return run_command(std::string(EFFORT_BINARY) + " " + args, output);
}

int run_command(const std::string& command, std::string* output) {
  std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  int status = pclose(p);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

const std::string& prepared_sample_data() {
  static TempDir* dir = nullptr;
  static std::string path;
  if (!dir) {
    dir = new TempDir();  // kept to the end of the process, like the data it holds
    path = *dir / "data";
    std::string out;
    if (run_cli("data prepare --source " + samples() + " --out " + path, &out) != 0) ADD_FAILURE() << out;
  }
  return path;
}

std::string log_line(const std::string& log, const std::string& rpc, const std::string& status) {
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);)
    if (line.find("rpc=" + rpc + " ") != std::string::npos && line.find("status=" + status) != std::string::npos)
      return line;
  return "";
}

std::vector<int> free_ports(int n) {
  std::vector<int> fds, ports;
  for (int i = 0; i < n; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      ADD_FAILURE() << "cannot find a free port: " << std::strerror(errno);
      if (fd >= 0) ::close(fd);
      break;
    }
    fds.push_back(fd);
    ports.push_back(ntohs(a.sin_port));
  }
  for (const int fd : fds) ::close(fd);
  if (static_cast<int>(ports.size()) < n) ports.assign(static_cast<size_t>(n), 0);
  return ports;
}

long field(const std::string& line, const std::string& key) {
  const size_t at = line.find(" " + key + "=");
  return at == std::string::npos ? -1 : std::atol(line.c_str() + at + key.size() + 2);
}

}  // namespace effort::test
