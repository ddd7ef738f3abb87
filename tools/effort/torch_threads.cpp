#include "tools/effort/torch_threads.h"

#include <torch/torch.h>

#include <cstdlib>
#include <thread>

#include "framework/core/log.h"

namespace effort::cli {

void set_torch_threads(int threads) {
  // EFFORT_TORCH_THREADS is what a launcher (ours, or a test runner sharing the cores between
  // jobs) gives this process when the command does not say.
  const char* given = std::getenv("EFFORT_TORCH_THREADS");
  const int from_env = given ? std::atoi(given) : 0;
  int n = threads > 0    ? threads
          : from_env > 0 ? from_env
                         : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(n);
  log::debug("torch intra-op threads: ", n);
}

}  // namespace effort::cli
