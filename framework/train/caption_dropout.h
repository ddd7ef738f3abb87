#pragma once
// Caption dropout for classifier-free guidance: which rows of a global batch train without
// their caption. Drawn for the whole batch from (seed, step) alone, so that every rank of a
// data-parallel job agrees and the union of their shards is the one-process batch.
#include <cstdint>
#include <random>
#include <vector>

namespace effort {

/// One independent draw per row with probability `p`.
inline std::vector<bool> caption_drops(int64_t rows, double p, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<bool> out;
  out.reserve(static_cast<size_t>(rows > 0 ? rows : 0));
  for (int64_t i = 0; i < rows; ++i) out.push_back(std::uniform_real_distribution<double>(0, 1)(rng) < p);
  return out;
}

}  // namespace effort
