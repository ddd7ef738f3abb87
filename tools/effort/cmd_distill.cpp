// effort distill --run TEACHER --run-dir DIR [k=v ...] [--resume auto|no] [--nproc N ...]
#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/train/distillation.h"
#include "tools/effort/command.h"
#include "tools/effort/ranked_training.h"

namespace effort::cli {
namespace {

int run_distill(const std::vector<std::string>& argv) {
  Args args(argv, ranked_flags({"run", "run-dir", "resume", "teacher-effort-term"}), {}, "distill");
  const std::string teacher = args.require("run"), run_dir = args.require("run-dir");
  std::vector<std::string> overrides = args.positional();
  // The spelling of the one field: distill.teacher_effort_term.
  if (args.has("teacher-effort-term"))
    overrides.push_back("distill.teacher_effort_term=" + args.get("teacher-effort-term"));
  const Config c = student_config(teacher, overrides);
  const std::string resume = args.get("resume", "auto");
  if (resume != "auto" && resume != "no")
    throw Error(ErrorCode::kInvalidArgument, "distill", "--resume must be auto or no");
  return run_ranked("distill", argv, args, c,
                    [&](TrainSync& sync) { distill_run(c, run_dir, resume == "auto", sync); });
}

}  // namespace
EFFORT_COMMAND(
    "distill", "distil a trained run into a few-step consistency student (1-4 steps) that every command reads as a run",
    std::string("effort distill --run TEACHER --run-dir DIR [key=value ...] [--teacher-effort-term W]\n"
                "       [--resume auto|no] [--threads N]\n"
                "       [--nproc N] [--nnodes M --node-rank K --master HOST:PORT] [--store tcp|file] "
                "[--store-file PATH] [--dist-timeout S]\n\n"
                "  Latent consistency distillation of TEACHER's denoiser with its classifier-free guidance: the\n"
                "  student starts as the teacher, takes the guidance weight as an input, and learns to reach the\n"
                "  end of the teacher's guided ODE from any point of a grid of every distill.skip-th timestep.\n"
                "  key=value may set distill.* (skip, ema, guidance_min/max, max_steps, loss, teacher_effort_term,\n"
                "  scaled_region_rows, region_scale_max, effort_loss), train.distill.*\n"
                "  (steps, batch_size, lr, ...), sampling.*, seed and train.threads. DIR is a run: sample,\n"
                "  serve, edit, transfer and eval read it, at --steps 1 to distill.max_steps.\n"
                "  --teacher-effort-term W (distill.teacher_effort_term): the teacher steps with the effort term\n"
                "  at weight W, every metric of each training motion steered toward its own effort, so that the\n"
                "  student's own few steps give the control the term gives (and need no term when sampled).\n") +
        kRankedUsage,
    run_distill);
}  // namespace effort::cli
