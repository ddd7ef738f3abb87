// effort sample --run DIR --prompt TEXT --frames N [--scale S] [--region R=...] --out J.npy [sampling.KEY=VALUE ...]
#include <cstdio>
#include <optional>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/motion/npy.h"
#include "framework/sampling/run_sampler.h"
#include "tools/effort/command.h"
#include "tools/effort/request_flags.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

int run_sample(const std::vector<std::string>& argv) {
  std::set<std::string> switches = request_switches();
  switches.insert("json");
  Args args(argv, with_request_flags({"run", "out", "features", "threads", "bvh", "gif"}), switches, "sample");
  set_torch_threads(static_cast<int>(parse_long(args.get("threads", "0"), "--threads")));
  // Positionals change the run's sampling settings for this command (sampling.effort_term_from=0.5).
  RunSampler sampler(args.require("run"), args.positional());
  const EffortRequest q = request_from_args(args);
  SampleRequest r = resolve_request(q, sampler.limits(), sampler.normaliser());
  warn_unknown_words(sampler.unknown_words(q.prompt), "--prompt");
  SampleResult s = sampler.generate(r);
  std::string out = args.require("out");
  write_motion_outputs(args, s.joints, s.features, sampler.skeleton());
  print_requested_and_measured(s.requested, s.measured, s.asked);
  if (args.has("json")) std::printf("%s\n", dump_json(s.measured.to_json()).c_str());
  log::info("wrote ", out, ": ", s.joints.frames, " frames x ", s.joints.joints, " joints at ", kEffortFps, " fps");
  return 0;
}

}  // namespace
EFFORT_COMMAND(
    "sample", "generate a motion from a trained run with per-region effort control",
    std::string("effort sample --run DIR ") + kRequestUsage +
        "\n       --out J.npy [--features F.npy] [--bvh M.bvh] [--gif M.gif] [--json] [--threads N] "
        "[sampling.KEY=VALUE ...]\n\n"
        "  Unset numbers take the run's (sampling.steps, guidance, effort_guidance, effort_term; 120 frames);\n"
        "  sampling.KEY=VALUE changes one of the run's sampling settings for this command (effort_term_from=0.5).\n"
        "  --region left_upper=1.3 scales a region's typical effort, =0 holds it still, =peak:0.03,collective:2.5 asks "
        "absolute values.\n"
        "  An effort past 1.5x the largest the run's training data holds for a region (effort_range.yaml) is refused,\n"
        "  naming the region, the value and the range, unless --allow-extrapolation is given.",
    run_sample);
}  // namespace effort::cli
