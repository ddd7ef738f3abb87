// effort config / effort sweep: resolve, validate and expand experiment files.
#include <cstdio>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"
#include "framework/eval/protocol_registry.h"
#include "framework/sweep/sweep.h"
#include "framework/sweep/sweep_runner.h"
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
  Args args(
      argv,
      {"run-dir", "jobs", "only", "nproc", "eval", "eval-seeds", "eval-steps", "eval-prompts", "eval-limit",
       "eval-evaluator", "status-every", "launcher", "slurm-partition", "slurm-time", "slurm-cpus", "nodes-per-point"},
      {"dry-run", "detach", "cancel"}, "sweep");
  Config c = load_with_overrides(args);
  auto runs = expand_sweep(c);
  const std::string name = c.has("name") ? c.at("name").as<std::string>() : "sweep";
  if (args.has("dry-run") || !args.has("run-dir")) {
    std::printf("%zu runs (all validated)\n", runs.size());
    for (const auto& r : runs) std::printf("  %-48s %s\n", r.name.c_str(), r.overrides_text().c_str());
    if (args.has("dry-run")) return 0;
    throw Error(ErrorCode::kInvalidArgument, "sweep",
                "give --run-dir DIR to train these runs (or --dry-run to only expand them)");
  }
  SweepOptions o;
  o.run_dir = args.get("run-dir");
  o.program = current_executable();
  o.launcher = args.get("launcher", "local");
  if (o.launcher != "local" && o.launcher != "slurm")
    throw Error(ErrorCode::kInvalidArgument, "--launcher", "'" + o.launcher + "' is not one of local, slurm");
  const bool slurm = o.launcher == "slurm";
  for (const char* flag : {"slurm-partition", "slurm-time", "slurm-cpus", "detach", "cancel"})
    if (args.has(flag) && !slurm)
      throw Error(ErrorCode::kInvalidArgument, std::string("--") + flag, "goes with --launcher slurm");
  o.slurm.partition = args.get("slurm-partition", "");
  o.slurm.time = args.get("slurm-time", "");
  o.slurm.cpus = args.integer("slurm-cpus", 1, 1, 1024);
  o.slurm.nodes_per_point = args.integer("nodes-per-point", 1, 1, 4096);
  o.slurm.detach = args.has("detach");
  o.slurm.cancel = args.has("cancel");
  // Under Slurm the scheduler decides how many points train at once unless --jobs caps it.
  o.jobs = args.has("jobs") || !slurm ? args.integer("jobs", 1, 1, 64) : 0;
  o.nproc = args.integer("nproc", 1, 1, 64);
  o.status_every_s = args.integer("status-every", 60, 1, 86400);
  for (const auto& list : args.all("only"))
    for (const auto& n : split(list, ','))
      if (!trim(n).empty()) o.only.push_back(trim(n));
  for (const auto& list : args.all("eval"))
    for (const auto& n : split(list, ',')) {
      std::string proto = trim(n);
      if (proto.empty()) continue;
      const ProtocolInfo& info = protocols::get(proto, "--eval");
      if (!info.per_run)
        throw Error(
            ErrorCode::kInvalidArgument, "--eval",
            "'" + proto + "' needs no trained run, so it is not run per point: run `effort eval " + proto + "` once");
      o.evals.push_back(proto);
    }
  std::vector<std::string> common;
  if (args.has("eval-seeds"))
    common.insert(common.end(), {"--seeds", std::to_string(args.integer("eval-seeds", 3, 1, 100))});
  if (args.has("eval-steps"))
    common.insert(common.end(), {"--steps", std::to_string(args.integer("eval-steps", 50, 1, 1000))});
  for (const auto& proto : o.evals) {
    std::vector<std::string> a = common;
    // Each protocol takes the forwarded flags it registered (framework/eval/protocol_registry.h):
    // modulation and effort-mae bring their own prompts, and only some take --limit.
    const std::set<std::string>& takes = protocols::get(proto, "--eval").sweep_flags;
    if (args.has("eval-prompts") && takes.count("prompts")) a.insert(a.end(), {"--prompts", args.get("eval-prompts")});
    if (args.has("eval-limit") && takes.count("limit"))
      a.insert(a.end(), {"--limit", std::to_string(args.integer("eval-limit", 0, 0, 1000000))});
    // A protocol that scores with the text-motion evaluator is refused here without one, not
    // after every point has trained.
    if (takes.count("evaluator")) {
      if (!args.has("eval-evaluator"))
        throw Error(ErrorCode::kInvalidArgument, "--eval",
                    "'" + proto + "' needs a trained evaluator: add --eval-evaluator DIR (`effort train-evaluator`)");
      a.insert(a.end(), {"--evaluator", args.get("eval-evaluator")});
    }
    o.eval_args[proto] = a;
  }
  SweepSummary s = run_sweep(name, runs, o);
  std::printf("%s", s.table().c_str());
  std::printf("recorded in %s/sweep.json\n", o.run_dir.c_str());
  if (s.interrupted) return 130;
  if (s.pending() > 0)
    std::printf("%d point(s) queued or running in Slurm: run the same command to follow them\n", s.pending());
  return s.failures() > 0 ? 1 : 0;
}

}  // namespace
EFFORT_COMMAND("config", "print an experiment's resolved config with the source of each value, or its errors",
               "effort config EXP.yaml [key.path=value ...] [--no-sources]", run_config);
EFFORT_COMMAND(
    "sweep", "train (and evaluate) every point of an experiment's sweep: block, or only expand and validate it",
    "effort sweep EXP.yaml [key=value ...] --dry-run\n"
    "       effort sweep EXP.yaml [key=value ...] --run-dir DIR [--jobs N] [--only NAME,...] [--nproc N]\n"
    "                    [--eval PROTOCOL,...] [--eval-seeds N] [--eval-steps N] [--eval-prompts FILE] [--eval-limit "
    "N]\n"
    "                    [--eval-evaluator DIR] [--status-every S]\n"
    "                    [--launcher local|slurm] [--slurm-partition P] [--slurm-time T] [--slurm-cpus N]\n"
    "                    [--nodes-per-point M] [--detach] [--cancel]\n\n"
    "  Trains every point into DIR/NAME/ (its resolved config in point.yaml, its output in train.log), up to --jobs at "
    "once\n"
    "  with the cores shared between them. A finished point is skipped and an interrupted one resumed, so the same\n"
    "  command continues a sweep; a failed point is reported and the others go on. --eval runs those protocols\n"
    "  (`effort eval NAME`) on every finished point into DIR/NAME/eval/ (`standard` scores with --eval-evaluator's\n"
    "  evaluator). DIR/sweep.json records every point;\n"
    "  `effort eval report --sweep DIR` tabulates the evaluations. Exit status 1 if a point or an evaluation failed.\n"
    "  --launcher slurm submits the points to train as one Slurm job array (each task `srun effort train`, on\n"
    "  --nodes-per-point nodes x --nproc ranks x --slurm-cpus cores) and the evaluations as jobs after it; it waits\n"
    "  with progress unless --detach. Run again, it reports on the jobs still in Slurm, resubmits failed or cancelled\n"
    "  points (they resume) and skips finished ones; Ctrl-C asks whether to scancel (--cancel: without asking).",
    run_sweep);
}  // namespace effort::cli
