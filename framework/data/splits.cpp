#include "framework/data/splits.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace effort {

std::map<std::string, std::string> stratified_split(const std::map<std::string, std::string>& stratum_of,
                                                    const SplitFractions& f, uint64_t seed) {
  std::map<std::string, std::vector<std::string>> strata;
  for (const auto& kv : stratum_of) strata[kv.second].push_back(kv.first);  // keys arrive sorted
  std::map<std::string, std::string> out;
  std::mt19937_64 rng(seed);
  for (auto& [name, keys] : strata) {
    for (size_t i = keys.size(); i > 1; --i) std::swap(keys[i - 1], keys[rng() % i]);
    size_t n = keys.size();
    size_t n_test = 0, n_val = 0;
    if (n >= 3) {
      n_test = std::max<size_t>(1, static_cast<size_t>(std::lround(f.test * n)));
      n_val = std::max<size_t>(1, static_cast<size_t>(std::lround(f.val * n)));
      if (n_test + n_val >= n) n_val = n - n_test - 1;
    }
    for (size_t i = 0; i < n; ++i) out[keys[i]] = i < n_test ? "test" : i < n_test + n_val ? "val" : "train";
  }
  return out;
}

}  // namespace effort
