#include "tools/effort/torch_threads.h"

#include <torch/torch.h>

#include <thread>

#include "framework/core/log.h"

namespace effort::cli {

void set_torch_threads(int threads) {
  int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(n);
  log::debug("torch intra-op threads: ", n);
}

}  // namespace effort::cli
