#include "framework/distributed/blas_kernel.h"

#include <dlfcn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/distributed/launcher.h"
#include "framework/motion/npy.h"
#include "framework/run/checkpoint_files.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

std::string cpu_field(const std::string& name) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(name, 0) == 0) {
      auto c = line.find(':');
      return c == std::string::npos ? "" : line.substr(c + 2);
    }
  return "";
}

KernelTiming probe(const std::string& coretype) {
  KernelTiming t;
  t.coretype = coretype;
  int fds[2];
  if (::pipe(fds) != 0) {
    t.error = "pipe failed";
    return t;
  }
  std::string exe = current_executable();
  pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    t.error = "fork failed";
    return t;
  }
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    if (coretype.empty())
      ::unsetenv("OPENBLAS_CORETYPE");
    else
      ::setenv("OPENBLAS_CORETYPE", coretype.c_str(), 1);
    ::setenv("OMP_NUM_THREADS", "1", 1);
    ::setenv("EFFORT_BLAS", "keep", 1);
    ::execl(exe.c_str(), exe.c_str(), "doctor", "--probe-matmul", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int st = 0;
  ::waitpid(pid, &st, 0);
  std::istringstream is(out);
  std::string word;
  while (is >> word) {
    if (word == "gflops")
      is >> t.gflops;
    else if (word == "core")
      is >> t.core;
  }
  if (WIFSIGNALED(st))
    t.error = std::string("crashed (") + strsignal(WTERMSIG(st)) + "): not supported on this CPU";
  else if (t.gflops < 0)
    t.error = "wrong results: not usable";
  else if (!WIFEXITED(st) || WEXITSTATUS(st) != 0 || !(t.gflops > 0))
    t.error = "failed";
  return t;
}

std::string cache_path() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  std::string base = xdg && *xdg ? xdg : std::string(home && *home ? home : "/tmp") + "/.cache";
  // Per CPU and OpenBLAS library, whatever kernel this process happens to run.
  std::string lib;
  Dl_info info{};
  if (void* sym = ::dlsym(RTLD_DEFAULT, "openblas_get_corename"); sym && ::dladdr(sym, &info) && info.dli_fname)
    lib = info.dli_fname;
  std::string key = digest_hex(cpu_field("model name") + "|" + cpu_field("flags") + "|" + lib);
  return base + "/effort/blas-" + key + ".yaml";
}

}  // namespace

std::string blas_core_name() {
  using Fn = char* (*)();
  auto fn = reinterpret_cast<Fn>(::dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  return fn ? std::string(fn()) : "";
}

double measure_matmul_gflops() {
  torch::set_num_threads(1);
  auto a = torch::randn({1024, 1024}), b = torch::randn({1024, 1024});
  auto c = torch::mm(a, b);  // warm-up
  // Some OpenBLAS builds compute wrong results with some kernels: a kernel must be right first.
  auto ad = a.to(torch::kFloat64), bd = b.to(torch::kFloat64);
  for (int64_t k = 0; k < 64; ++k) {
    int64_t i = (k * 131) % 1024, j = (k * 197 + 7) % 1024;
    double want = (ad[i] * bd.select(1, j)).sum().item<double>(), got = c[i][j].item<double>();
    if (std::abs(got - want) > 1e-3 * (1 + std::abs(want))) return -1;
  }
  double best = 0;
  for (int round = 0; round < 3; ++round) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 2; ++i) c = torch::mm(a, b);
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, 2 * 2.0 * 1024 * 1024 * 1024 / s / 1e9);
  }
  return best;
}

std::vector<KernelTiming> measure_blas_kernels() {
  std::set<std::string> flags;
  {
    std::istringstream is(cpu_field("flags"));
    std::string f;
    while (is >> f) flags.insert(f);
  }
  std::vector<std::string> candidates{""};
  if (flags.count("avx")) candidates.push_back("Sandybridge");
  if (flags.count("avx2")) candidates.push_back("Haswell");
  if (flags.count("avx2")) candidates.push_back("Zen");
  if (flags.count("avx512f")) candidates.push_back("SkylakeX");
  if (flags.count("avx512_bf16")) candidates.push_back("Cooperlake");
  std::vector<KernelTiming> out;
  std::set<std::string> seen;
  for (const auto& c : candidates) {
    KernelTiming t = probe(c);
    // Two names for one kernel (the automatic choice is one of them) are measured once.
    if (!t.core.empty() && !seen.insert(t.core).second) continue;
    out.push_back(t);
  }
  return out;
}

std::string fastest_blas_coretype(std::string& why) {
  std::string path = cache_path();
  std::error_code ec;
  if (fs::exists(path, ec)) {
    try {
      YAML::Node n = YAML::Load(read_file(path));
      why = n["why"].as<std::string>() + " (cached in " + path + "; `effort doctor` measures again)";
      return n["coretype"].as<std::string>();
    } catch (const std::exception&) {
      // A damaged cache is measured again.
    }
  }
  return remember_blas_choice(measure_blas_kernels(), why);
}

std::string remember_blas_choice(const std::vector<KernelTiming>& timings, std::string& why) {
  std::string path = cache_path();
  const KernelTiming* automatic = nullptr;
  const KernelTiming* best = nullptr;
  for (const auto& t : timings) {
    if (!t.error.empty()) continue;
    if (t.coretype.empty()) automatic = &t;
    if (!best || t.gflops > best->gflops) best = &t;
  }
  std::string choice;
  char buf[256];
  if (!automatic || !best) {
    why = "could not measure the BLAS kernels; keeping OpenBLAS's choice";
  } else if (best != automatic && best->gflops > 1.1 * automatic->gflops) {
    choice = best->coretype;
    std::snprintf(buf, sizeof buf, "OPENBLAS_CORETYPE=%s: %.1f GFLOP/s against %.1f for OpenBLAS's own choice (%s)",
                  choice.c_str(), best->gflops, automatic->gflops, automatic->core.c_str());
    why = buf;
  } else {
    std::snprintf(buf, sizeof buf, "OpenBLAS's own kernel (%s, %.1f GFLOP/s) is as fast as any alternative",
                  automatic->core.c_str(), automatic->gflops);
    why = buf;
  }
  try {
    fs::create_directories(fs::path(path).parent_path());
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << "coretype" << YAML::Value << choice << YAML::Key << "why" << YAML::Value << why
      << YAML::EndMap;
    write_file_atomic(path, std::string(e.c_str()) + "\n");
  } catch (const std::exception&) {
    // Without a cache the next start measures again; nothing else is lost.
  }
  return choice;
}

std::string apply_fastest_blas(bool for_children) {
  const char* set = std::getenv("OPENBLAS_CORETYPE");
  const char* mode = std::getenv("EFFORT_BLAS");
  if (set && *set) {
    if (std::getenv("EFFORT_BLAS_REEXEC"))
      log::info("BLAS: now running kernel ", blas_core_name(), " (OPENBLAS_CORETYPE=", set, ")");
    else
      log::info("BLAS: OPENBLAS_CORETYPE=", set, " as set by the user (kernel ", blas_core_name(), ")");
    return "";
  }
  if (mode && std::string(mode) == "keep") return "";
  if (blas_core_name().empty()) return "";
  std::string why;
  std::string choice = fastest_blas_coretype(why);
  log::info("BLAS: ", why);
  if (choice.empty() || for_children) return choice;
  ::setenv("OPENBLAS_CORETYPE", choice.c_str(), 1);
  ::setenv("EFFORT_BLAS_REEXEC", "1", 1);
  std::string exe = current_executable();
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> args;
  std::string a;
  while (std::getline(in, a, '\0')) args.push_back(a);
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);
  ::execv(exe.c_str(), argv.data());
  log::warn("BLAS: cannot re-execute under OPENBLAS_CORETYPE=", choice, "; going on with OpenBLAS's own choice");
  return "";
}

}  // namespace effort
