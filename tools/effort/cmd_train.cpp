// effort train EXP.yaml [k=v ...] --run-dir DIR [--stage all|vae|denoiser] [--resume auto|no]
#include <torch/torch.h>

#include <thread>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/schema.h"
#include "framework/train/experiment_runner.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

int run_train(const std::vector<std::string>& argv) {
  Args args(argv, {"run-dir", "stage", "resume"}, {}, "train");
  Config c = Config::load(args.positional_at(0, "an experiment file (EXP.yaml)"));
  for (size_t i = 1; i < args.positional().size(); ++i) c.apply_override(args.positional()[i]);
  validate_experiment(c);
  std::string resume = args.get("resume", "auto");
  if (resume != "auto" && resume != "no") throw Error(ErrorCode::kInvalidArgument, "train", "--resume must be auto or no");
  set_torch_threads(static_cast<int>(c.at("train.threads").as<long>()));
  train_experiment(c, args.require("run-dir"), args.get("stage", "all"), resume == "auto");
  return 0;
}

}  // namespace
EFFORT_COMMAND("train", "train an experiment's VAE (stage 1) and denoiser (stage 2) into a run folder",
               "effort train EXP.yaml [key=value ...] --run-dir DIR [--stage all|vae|denoiser] [--resume auto|no]", run_train);
}  // namespace effort::cli
