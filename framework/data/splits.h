#pragma once
// Train/val/test assignment by clip, stratified by a label, with a fixed seed (the same on every
// platform: our own Fisher-Yates over mt19937_64's specified output).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace effort {

/// Fractions of clips per split; the rest goes to train.
struct SplitFractions {
  double val = 0.15, test = 0.05;
};

/// Assigns each key ("train" / "val" / "test"). Every stratum with at least 3 clips gets at least
/// one clip in each split.
std::map<std::string, std::string> stratified_split(const std::map<std::string, std::string>& stratum_of,
                                                    const SplitFractions& f, uint64_t seed);

}  // namespace effort
