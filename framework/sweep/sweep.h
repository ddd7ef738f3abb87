#pragma once
// `sweep:` blocks: an ablation declared in YAML, expanded into runs that are each validated
// before any of them starts.
//   sweep:
//     mode: grid | zip | list
//     params: {conditioning.type: [ema, global_embedding], train.lr: [1e-4, 5e-4]}   # grid, zip
//     runs: [{name: peak_only, set: {conditioning.metrics: [peak]}}, ...]             # list
//     exclude: [{conditioning.type: global_embedding, train.lr: 1e-4}]
//     seeds: [1, 2, 3]    # every point once per training seed: NAME-seed1, ... (seed=1, ...)
#include <yaml-cpp/yaml.h>

#include <string>
#include <utility>
#include <vector>

#include "framework/core/config.h"

namespace effort {

/// One expanded run: its name, overrides (dotted key -> value) and resolved, validated config.
struct SweepRun {
  std::string name;
  std::vector<std::pair<std::string, YAML::Node>> overrides;
  Config config;
  std::string overrides_text() const;  // "a.b=v c=d"
};

/// Expands `base`'s sweep block. Every run is validated; all problems of all runs are reported
/// together (kConfig). A config without `sweep:` yields one run.
std::vector<SweepRun> expand_sweep(const Config& base);

}  // namespace effort
