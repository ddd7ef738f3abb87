// effort config / effort sweep: resolve, validate and expand experiment files.
#include <cstdio>

#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/sweep/sweep.h"
#include "tools/effort/command.h"

namespace effort::cli {
namespace {

Config load_with_overrides(const Args& args) {
  Config c = Config::load(args.positional_at(0, "an experiment file (EXP.yaml)"));
  for (size_t i = 1; i < args.positional().size(); ++i) c.apply_override(args.positional()[i]);
  return c;
}

int run_config(const std::vector<std::string>& argv) {
  Args args(argv, {}, {"no-sources"}, "config");
  Config c = load_with_overrides(args);
  validate_experiment(c);
  std::fputs(c.dump(!args.has("no-sources")).c_str(), stdout);
  return 0;
}

int run_sweep(const std::vector<std::string>& argv) {
  Args args(argv, {}, {"dry-run"}, "sweep");
  Config c = load_with_overrides(args);
  auto runs = expand_sweep(c);
  std::printf("%zu runs (all validated)\n", runs.size());
  for (const auto& r : runs) std::printf("  %-48s %s\n", r.name.c_str(), r.overrides_text().c_str());
  if (!args.has("dry-run")) {
    std::fprintf(stderr, "effort sweep: only --dry-run is available until `effort train` exists\n");
    return 2;
  }
  return 0;
}

}  // namespace
EFFORT_COMMAND("config", "print an experiment's resolved config with the source of each value, or its errors",
               "effort config EXP.yaml [key.path=value ...] [--no-sources]", run_config);
EFFORT_COMMAND("sweep", "expand and validate an experiment's sweep: block", "effort sweep EXP.yaml [key=value ...] --dry-run", run_sweep);
}  // namespace effort::cli
