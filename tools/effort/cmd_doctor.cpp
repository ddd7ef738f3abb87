// effort doctor: what this machine gives training (cores, threads, the BLAS kernel and its speed).
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <thread>

#include "framework/distributed/blas_kernel.h"
#include "tools/effort/command.h"

namespace effort::cli {
namespace {

int run_doctor(const std::vector<std::string>& argv) {
  Args args(argv, {}, {"probe-matmul"}, "doctor");
  if (args.has("probe-matmul")) {
    double g = measure_matmul_gflops();
    std::printf("gflops %.3f core %s\n", g, blas_core_name().c_str());
    return 0;
  }
  const char* set = std::getenv("OPENBLAS_CORETYPE");
  std::printf("cores:            %u\n", std::thread::hardware_concurrency());
  std::printf(
      "torch threads:    %d at start (effort train uses train.threads, or every core; --nproc N gives each rank "
      "cores/N)\n",
      torch::get_num_threads());
  std::printf("BLAS kernel:      %s (OPENBLAS_CORETYPE %s)\n",
              blas_core_name().empty() ? "not OpenBLAS" : blas_core_name().c_str(),
              set && *set ? set : "unset: OpenBLAS's own choice");
  const double here = measure_matmul_gflops();
  if (here < 0)
    std::printf("matmul here:      WRONG RESULTS with this kernel: set another OPENBLAS_CORETYPE (see below)\n\n");
  else
    std::printf("matmul here:      %.1f GFLOP/s (1 thread, 1024x1024 float)\n\n", here);
  if (blas_core_name().empty()) return 0;
  std::printf("%-28s %-14s %s\n", "OPENBLAS_CORETYPE", "kernel", "GFLOP/s (1 thread, each in a child process)");
  auto timings = measure_blas_kernels();
  for (const auto& t : timings) {
    char g[32];
    std::snprintf(g, sizeof g, "%.1f", t.gflops);
    std::printf("%-28s %-14s %s\n", t.coretype.empty() ? "(unset: automatic)" : t.coretype.c_str(), t.core.c_str(),
                t.error.empty() ? g : t.error.c_str());
  }
  std::string why;
  std::string choice = remember_blas_choice(timings, why);
  if (!choice.empty())
    std::printf(
        "\nset: export OPENBLAS_CORETYPE=%s\n  %s\n  `effort train` applies it by itself unless OPENBLAS_CORETYPE is "
        "set or EFFORT_BLAS=keep\n",
        choice.c_str(), why.c_str());
  else
    std::printf("\n%s: nothing to set.\n", why.c_str());
  return 0;
}

}  // namespace
EFFORT_COMMAND("doctor", "cores, torch threads, the BLAS kernel in use and matmul speed under each kernel worth trying",
               "effort doctor", run_doctor);
}  // namespace effort::cli
