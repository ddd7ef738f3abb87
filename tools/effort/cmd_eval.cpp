// effort eval consistency --run DIR --out OUT [--seeds 3] [--steps 50] [--prompts FILE] [--batch 8]
#include <cstdio>
#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/eval/consistency_protocol.h"
#include "framework/motion/npy.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {


int run_consistency_cmd(const std::vector<std::string>& argv) {
  Args args(argv, {"run", "out", "seeds", "steps", "prompts", "batch", "threads", "frames"}, {"json"}, "eval consistency");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  const std::string out = args.require("out");
  const std::string prompts_file = args.get("prompts", "experiments/eval/prompts.yaml");
  auto prompts = load_eval_prompts(prompts_file);
  RunSampler sampler(args.require("run"));
  ProtocolOptions o;
  o.seeds = args.integer("seeds", 3, 1, 100);
  o.steps = args.integer("steps", 50, 1, sampler.limits().max_steps);
  o.frames = args.integer("frames", 120, sampler.limits().min_frames, sampler.limits().max_frames);
  o.batch = args.integer("batch", 8, 1, 256);
  log::info("consistency: ", prompts.size(), " prompts x ", o.scales.size(), " scales x ", o.seeds, " seeds, ", o.frames, " frames, DDIM ", o.steps,
            ", guidance ", sampler.limits().default_guidance);
  Consistency c = run_consistency(sampler, prompts, o);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error(ErrorCode::kIo, out, "cannot create the output folder: " + ec.message());
  write_file_atomic(out + "/consistency.json", c.to_json() + "\n");
  if (args.has("json")) {
    std::printf("%s\n", c.to_json().c_str());
    return 0;
  }
  std::printf("structural monotonicity (p < 0.05, rho > 0.5), %zu prompts x 7 regions:\n", c.prompts.size());
  std::printf("  seed-averaged points: peak %.1f %%, collective %.1f %%\n", c.peak_pct, c.collective_pct);
  std::printf("  all %d samples:       peak %.1f %%, collective %.1f %%\n", static_cast<int>(o.scales.size()) * o.seeds, c.peak_pct_all, c.collective_pct_all);
  std::printf("Laban monotonicity per prompt: weight %.1f %%, time %.1f %%, flow %.1f %%\n", c.weight_pct, c.time_pct, c.flow_pct);
  std::printf("%-30s %s\n", "prompt", "peak rho per region (root .. head)");
  for (const auto& p : c.prompts) {
    std::printf("%-30s", p.prompt.text.c_str());
    for (const auto& s : p.peak) std::printf(" %6.2f%s", s.rho, controlled(s) ? "*" : " ");
    std::printf("\n");
  }
  log::info("wrote ", out, "/consistency.json");
  return 0;
}

}  // namespace
EFFORT_COMMAND("eval consistency", "metric-to-motion consistency (paper IV-B): Spearman of every region's effort against the scale, and Laban monotonicity",
               "effort eval consistency --run DIR --out OUT [--seeds 3] [--steps 50] [--frames 120] [--prompts experiments/eval/prompts.yaml] "
               "[--batch 8] [--threads N] [--json]",
               run_consistency_cmd);
}  // namespace effort::cli
