// effort train-evaluator EXP.yaml [k=v ...] --run-dir DIR [--resume auto|no] [--threads N]
#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/schema.h"
#include "framework/distributed/blas_kernel.h"
#include "framework/eval/evaluator_report.h"
#include "framework/train/evaluator_training.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

int run_train_evaluator(const std::vector<std::string>& argv) {
  Args args(argv, {"run-dir", "resume", "threads"}, {}, "train-evaluator");
  Config c = Config::load(args.positional_at(0, "an experiment file (EXP.yaml)"));
  for (size_t i = 1; i < args.positional().size(); ++i) c.apply_override(args.positional()[i]);
  validate_experiment(c);
  const std::string resume = args.get("resume", "auto");
  if (resume != "auto" && resume != "no")
    throw Error(ErrorCode::kInvalidArgument, "--resume", "must be auto or no, got '" + resume + "'");
  const std::string run_dir = args.require("run-dir");
  apply_fastest_blas(false);
  set_torch_threads(args.integer("threads", c.at("train.threads").as<long>(), 0, 1024));
  const EvaluatorTraining trained = train_evaluator(c, run_dir, resume == "auto");
  write_evaluator_report(c, run_dir, trained.steps, trained.best_val);
  return 0;
}

}  // namespace
EFFORT_COMMAND("train-evaluator",
               "train the text-motion evaluator of `effort eval standard` (FID, R-precision) into a run folder",
               "effort train-evaluator EXP.yaml [key=value ...] --run-dir DIR [--resume auto|no] [--threads N]\n\n"
               "  Trains the experiment's `evaluator:` section (experiments/evaluator.yaml) on the training split's "
               "original clips,\n"
               "  validates on the val split's and scores the best weights on the test split's real clips "
               "(R-precision, content and\n"
               "  style retrieval) into DIR/evaluator.json. Checkpoints, metrics.jsonl and --resume as `effort train`.",
               run_train_evaluator);
}  // namespace effort::cli
