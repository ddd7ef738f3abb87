#pragma once
// Every figure a bench prints is also appended as one JSON line to a results file, so that runs on
// different days, machines and commits can be plotted side by side: the figure, its value and
// unit, the bench's parameters, the machine (host, cores, CPU model), the BLAS kernel that ran
// (OPENBLAS_CORETYPE as set and the kernel OpenBLAS reports), torch threads and the commit the
// checkout is at when the bench runs (with -dirty for changes not committed): run a bench from the
// build of the checkout it measures.
// The file is $EFFORT_BENCH_RESULTS, else runs/bench/results.jsonl under the working folder.
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/distributed/blas_kernel.h"

namespace effort::bench {

/// The first line a shell command prints, "" when it fails.
inline std::string first_line_of(const std::string& command) {
  FILE* p = popen((command + " 2>/dev/null").c_str(), "r");
  if (!p) return "";
  char buf[512] = {0};
  std::string out = std::fgets(buf, sizeof buf, p) ? buf : "";
  pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

/// What identifies the machine and the build a figure was measured on.
inline Json machine_record() {
  static const Json m = [] {
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    std::string cpu;
    std::ifstream info("/proc/cpuinfo");
    for (std::string line; std::getline(info, line);)
      if (line.rfind("model name", 0) == 0) {
        const size_t colon = line.find(':');
        cpu = colon == std::string::npos || colon + 2 > line.size() ? "" : line.substr(colon + 2);
        break;
      }
    std::string commit = "unknown";
#ifdef EFFORT_SOURCE_DIR
    const std::string git = "git -C '" + std::string(EFFORT_SOURCE_DIR) + "' ";
    if (std::string c = first_line_of(git + "rev-parse --short HEAD"); !c.empty())
      commit = c + (first_line_of(git + "status --porcelain").empty() ? "" : "-dirty");
#endif
    const char* coretype = std::getenv("OPENBLAS_CORETYPE");
    return Json{{"host", host},
                {"cores", std::max(1u, std::thread::hardware_concurrency())},
                {"cpu", cpu},
                {"openblas_coretype", coretype ? coretype : ""},
                {"blas_kernel", blas_core_name()},
                {"commit", commit}};
  }();
  return m;
}

/// Appends one figure. `params` are the bench's settings (sizes, batch, clients, ...).
inline void record(const std::string& bench, const std::string& figure, double value, const std::string& unit,
                   const Json& params = Json::object()) {
  const char* env = std::getenv("EFFORT_BENCH_RESULTS");
  const std::filesystem::path path = env && *env ? env : "runs/bench/results.jsonl";
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const Json line = {{"bench", bench},
                     {"figure", figure},
                     {"value", json_number(value)},
                     {"unit", unit},
                     {"params", params},
                     {"torch_threads", torch::get_num_threads()},
                     {"machine", machine_record()},
                     {"time", when}};
  std::ofstream out(path, std::ios::app);
  out << dump_json(line) << "\n";
  if (!out) log::warn(path.string(), ": cannot append the bench result");
}

}  // namespace effort::bench
