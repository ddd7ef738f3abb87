#include "tools/effort/ranked_training.h"

#include <cstdlib>
#include <thread>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"
#include "framework/distributed/blas_kernel.h"
#include "framework/distributed/dist_settings.h"
#include "framework/distributed/launcher.h"
#include "framework/distributed/process_group.h"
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

}  // namespace

const char* const kRankedUsage =
    "  --nproc N       start N ranks on this machine (data-parallel over Gloo; the batch_size stays the global "
    "batch)\n"
    "  --nnodes M      machines taking part; run the same command on each with its --node-rank K and rank 0's "
    "--master\n"
    "  --store file    rendezvous through a FileStore (one machine, or --store-file on a shared filesystem)\n"
    "  --dist-timeout  seconds after which a silent rank ends the job with an error naming it (default 60)\n"
    "  --threads N     torch threads per process (default: train.threads, or the cores divided among the ranks)\n"
    "  A process started with torchrun's RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT joins that job as that rank.";

std::set<std::string> ranked_flags(std::set<std::string> own) {
  for (const char* f : kDistFlags) own.insert(f);
  own.insert("threads");
  return own;
}

int run_ranked(const std::string& command, const std::vector<std::string>& argv, const Args& args, const Config& config,
               const std::function<void(TrainSync&)>& body) {
  std::map<std::string, std::string> dist_flags;
  for (const char* f : kDistFlags)
    if (args.has(f)) dist_flags[f] = args.get(f);
  DistSettings ds = resolve_dist_settings(config, environment(), dist_flags);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const long conf_threads = config.at("train.threads").as<long>();

  if (ds.launcher()) {
    LaunchPlan plan;
    plan.argv.push_back(current_executable());
    for (const std::string& word : split(command, ' ')) plan.argv.push_back(word);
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
    body(single_process());
    return 0;
  }
  // Started by another launcher (torchrun, a scheduler): this process says which rank it is.
  if (!std::getenv("EFFORT_LAUNCHER")) log::set_rank(ds.rank);
  DistGroup group(ds);
  body(group);
  group.close();
  return 0;
}

}  // namespace effort::cli
