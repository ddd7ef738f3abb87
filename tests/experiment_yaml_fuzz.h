#pragma once
// The experiment-file fuzz, shared by the torch-free tests (where only the framework's sections
// are known: most points fail validation, the YAML reader is what is tried) and the service
// tests (every plugin's schema registered: validation and sweep expansion are tried in depth).
#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/sweep/sweep.h"
#include "tests/fuzz_mutator.h"

namespace effort::test {

inline void fuzz_experiment_yaml(const std::string& what, int mutations) {
  // The shipped ablation sweep resolved into one file: every section, a sweep block and lists.
  const std::string valid = Config::load(std::string(EFFORT_SOURCE_DIR) + "/experiments/ablations.yaml").dump(false);
  fuzz(what, valid, mutations, [](const std::string& text) {
    Config c = Config::parse(text, "fuzz.yaml");
    // The schema's verdict is an Error, as is the reader's: both are the outcomes wanted.
    try {
      Config checked = c;
      validate_experiment(checked);
      if (c.has("sweep")) expand_sweep(c);
    } catch (const Error& e) {
      if (e.code() == ErrorCode::kInternal) throw;
    }
  });
}

}  // namespace effort::test
