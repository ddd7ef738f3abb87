#pragma once
// What every bench's main() does first: the process memory settings the `effort` binary uses,
// line-buffered output, and `--name N` integer flags after the run folder.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "framework/core/malloc_tuning.h"
#include "framework/model/tensor_block_cache.h"

namespace effort::bench {

/// Returns false (having printed `usage`) when no run folder was given; `flags` holds the
/// defaults, overwritten by the ones given.
inline bool start(int argc, char** argv, const char* usage, std::map<std::string, int>& flags) {
  keep_tensor_memory_in_process();
  install_tensor_block_cache();
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s\n", usage);
    return false;
  }
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string f = argv[i];
    if (f.rfind("--", 0) == 0 && flags.count(f.substr(2))) flags[f.substr(2)] = std::atoi(argv[i + 1]);
  }
  return true;
}

}  // namespace effort::bench
