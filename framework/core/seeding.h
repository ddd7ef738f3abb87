#pragma once
// Seeds derived from (seed, step, stream) rather than carried in state: a training step's random
// draws then depend only on the experiment's seed and the step, so a run resumes bit-identically
// and the same global batch is drawn whatever the number of ranks.
#include <cstdint>

namespace effort {

/// splitmix64 of the combination: well-mixed, cheap, and the same on every platform.
inline uint64_t mix_seed(uint64_t seed, uint64_t a, uint64_t b = 0) {
  uint64_t x = seed;
  for (uint64_t v : {a, b}) {
    x += 0x9E3779B97F4A7C15ull + v;
    uint64_t z = x;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    x = z ^ (z >> 31);
  }
  return x;
}

}  // namespace effort
