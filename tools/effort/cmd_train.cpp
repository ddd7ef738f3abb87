// effort train EXP.yaml [k=v ...] --run-dir DIR [--stage all|vae|denoiser] [--resume auto|no]
//   [--nproc N] [--nnodes M --node-rank K --master HOST:PORT] [--store tcp|file] [--store-file F]
//   [--dist-timeout S] [--threads N]
#include <torch/torch.h>

#include <cstdlib>
#include <filesystem>
#include <thread>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"
#include "framework/distributed/blas_kernel.h"
#include "framework/distributed/dist_settings.h"
#include "framework/distributed/launcher.h"
#include "framework/distributed/process_group.h"
#include "framework/train/experiment_runner.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

const char* const kDistFlags[] = {"nproc", "nnodes", "node-rank", "master", "store", "store-file", "dist-timeout"};

int parse_threads(const std::string& text, const std::string& what) {
  long v = parse_long(text, what);
  if (v < 1 || v > 1024)
    throw Error(ErrorCode::kInvalidArgument, what,
                std::to_string(v) + " is outside the allowed range [1, 1024] of thread counts");
  return static_cast<int>(v);
}

int run_train(const std::vector<std::string>& argv) {
  std::set<std::string> flags{"run-dir", "stage", "resume", "threads"};
  for (const char* f : kDistFlags) flags.insert(f);
  Args args(argv, flags, {}, "train");
  Config c = Config::load(args.positional_at(0, "an experiment file (EXP.yaml)"));
  for (size_t i = 1; i < args.positional().size(); ++i) c.apply_override(args.positional()[i]);
  validate_experiment(c);
  std::string resume = args.get("resume", "auto");
  if (resume != "auto" && resume != "no")
    throw Error(ErrorCode::kInvalidArgument, "train", "--resume must be auto or no");
  std::string stage = args.get("stage", "all");
  if (stage != "all" && stage != "vae" && stage != "denoiser")
    throw Error(ErrorCode::kInvalidArgument, "train", "--stage must be all, vae or denoiser, got '" + stage + "'");
  std::string run_dir = args.require("run-dir");
  std::map<std::string, std::string> dist_flags;
  for (const char* f : kDistFlags)
    if (args.has(f)) dist_flags[f] = args.get(f);
  DistSettings ds = resolve_dist_settings(c, environment(), dist_flags);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const long conf_threads = c.at("train.threads").as<long>();

  if (ds.launcher()) {
    LaunchPlan plan;
    plan.argv.push_back(current_executable());
    plan.argv.push_back("train");
    plan.argv.insert(plan.argv.end(), argv.begin(), argv.end());
    plan.settings = ds;
    plan.threads_per_rank = args.has("threads") ? parse_threads(args.get("threads"), "--threads")
                            : conf_threads > 0  ? static_cast<int>(conf_threads)
                                                : std::max(1, cores / ds.nproc);
    std::string coretype = apply_fastest_blas(true);
    if (!coretype.empty()) plan.env["OPENBLAS_CORETYPE"] = coretype;
    return launch_ranks(plan);
  }

  // A process of its own (not one of our launcher's ranks) picks its BLAS kernel itself.
  if (!std::getenv("EFFORT_LAUNCHER")) apply_fastest_blas(false);
  const char* env_threads = std::getenv("EFFORT_TORCH_THREADS");
  int threads = args.has("threads") ? parse_threads(args.get("threads"), "--threads")
                : env_threads       ? parse_threads(env_threads, "EFFORT_TORCH_THREADS")
                : conf_threads > 0  ? static_cast<int>(conf_threads)
                                    : std::max(1, cores / std::max(1, ds.local_world_size));
  set_torch_threads(threads);
  if (!ds.distributed()) {
    train_experiment(c, run_dir, stage, resume == "auto");
    return 0;
  }
  // Started by another launcher (torchrun, a scheduler): this process says which rank it is.
  if (!std::getenv("EFFORT_LAUNCHER")) log::set_rank(ds.rank);
  DistGroup group(ds);
  train_experiment(c, run_dir, stage, resume == "auto", group);
  group.close();
  return 0;
}

}  // namespace
EFFORT_COMMAND(
    "train", "train an experiment's VAE (stage 1) and denoiser (stage 2) into a run folder, on one process or many",
    "effort train EXP.yaml [key=value ...] --run-dir DIR [--stage all|vae|denoiser] [--resume auto|no] [--threads N]\n"
    "       [--nproc N] [--nnodes M --node-rank K --master HOST:PORT] [--store tcp|file] [--store-file PATH] "
    "[--dist-timeout S]\n\n"
    "  --nproc N       start N ranks on this machine (data-parallel over Gloo; train.*.batch_size stays the global "
    "batch)\n"
    "  --nnodes M      machines taking part; run the same command on each with its --node-rank K and rank 0's "
    "--master\n"
    "  --store file    rendezvous through a FileStore (one machine, or --store-file on a shared filesystem)\n"
    "  --dist-timeout  seconds after which a silent rank ends the job with an error naming it (default 60)\n"
    "  --threads N     torch threads per process (default: train.threads, or the cores divided among the ranks)\n"
    "  A process started with torchrun's RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT joins that job as that rank.",
    run_train);
}  // namespace effort::cli
