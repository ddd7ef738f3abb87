#pragma once
// OpenBLAS picks its kernel once, at load, from the CPU (or from OPENBLAS_CORETYPE). On some CPUs
// here its own choice runs sgemm several times slower than another kernel it ships, so the
// launcher measures the candidates in child processes (`effort doctor --probe-matmul`), keeps the
// result in a cache file per CPU model, and starts ranks under the fastest one.
#include <string>
#include <vector>

namespace effort {

/// The kernel OpenBLAS runs in this process ("" if it is not OpenBLAS).
std::string blas_core_name();

/// 1-thread 1024x1024 float matmul GFLOP/s in this process; -1 if its results are wrong.
double measure_matmul_gflops();

/// One candidate's measurement in a child process.
struct KernelTiming {
  std::string coretype;  // "" = OpenBLAS's automatic choice
  std::string core;      // what the child reported it ran
  double gflops = 0;
  std::string error;  // why it could not be measured
};

/// The automatic choice and every alternative this CPU can run, each measured in a child.
std::vector<KernelTiming> measure_blas_kernels();

/// The choice these timings make ("" = keep the automatic one), with the line that says why;
/// written to the cache file that later starts read.
std::string remember_blas_choice(const std::vector<KernelTiming>& timings, std::string& why);

/// The OPENBLAS_CORETYPE to use, from the cache or measured now ("" = keep the automatic
/// choice); `why` gets the one line to tell the user.
std::string fastest_blas_coretype(std::string& why);

/// For `effort train`: unless OPENBLAS_CORETYPE is set or EFFORT_BLAS=keep, re-executes this
/// process under the fastest kernel before any work (returns only if nothing changes). With
/// `for_children`, instead returns the variable to give child ranks ("" = none).
std::string apply_fastest_blas(bool for_children);

}  // namespace effort
