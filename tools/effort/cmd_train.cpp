// effort train EXP.yaml [k=v ...] --run-dir DIR [--stage all|vae|denoiser|distill] [--resume auto|no]
//   [--nproc N] [--nnodes M --node-rank K --master HOST:PORT] [--store tcp|file] [--store-file F]
//   [--dist-timeout S] [--threads N]   (--stage distill: the run's consistency student)
#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/train/experiment_runner.h"
#include "tools/effort/command.h"
#include "tools/effort/ranked_training.h"

namespace effort::cli {
namespace {

int run_train(const std::vector<std::string>& argv) {
  Args args(argv, ranked_flags({"run-dir", "stage", "resume"}), {}, "train");
  Config c = Config::load(args.positional_at(0, "an experiment file (EXP.yaml)"));
  for (size_t i = 1; i < args.positional().size(); ++i) c.apply_override(args.positional()[i]);
  validate_experiment(c);
  std::string resume = args.get("resume", "auto");
  if (resume != "auto" && resume != "no")
    throw Error(ErrorCode::kInvalidArgument, "train", "--resume must be auto or no");
  std::string stage = args.get("stage", "all");
  if (stage != "all" && stage != "vae" && stage != "denoiser" && stage != "distill")
    throw Error(ErrorCode::kInvalidArgument, "train",
                "--stage must be all, vae, denoiser or distill, got '" + stage + "'");
  std::string run_dir = args.require("run-dir");
  return run_ranked("train", argv, args, c,
                    [&](TrainSync& sync) { train_experiment(c, run_dir, stage, resume == "auto", sync); });
}

}  // namespace
EFFORT_COMMAND(
    "train", "train an experiment's VAE (stage 1) and denoiser (stage 2) into a run folder, on one process or many",
    std::string(
        "effort train EXP.yaml [key=value ...] --run-dir DIR [--stage all|vae|denoiser|distill] [--resume auto|no] "
        "[--threads N]\n"
        "       [--nproc N] [--nnodes M --node-rank K --master HOST:PORT] [--store tcp|file] [--store-file PATH] "
        "[--dist-timeout S]\n\n"
        "  With distill.after_training: true, `all` ends with the distill stage: the trained run's few-step\n"
        "  consistency student in DIR/student (as `effort distill` makes it, with the run's distill.* and\n"
        "  train.distill.*); `--stage distill` runs that stage alone.\n\n") +
        kRankedUsage,
    run_train);
}  // namespace effort::cli
