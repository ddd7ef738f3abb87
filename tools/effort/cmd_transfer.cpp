// effort transfer --run DIR --from SRC.(npy|bvh) --prompt TEXT [--relative | --absolute] --out OUT.npy
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/motion/motion_file.h"
#include "framework/sampling/effort_transfer.h"
#include "tools/effort/command.h"
#include "tools/effort/request_flags.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

int run_transfer(const std::vector<std::string>& argv) {
  std::set<std::string> switches = request_switches();
  switches.insert({"json", "relative", "absolute"});
  Args args(argv,
            with_request_flags({"run", "from", "from-prompt", "preset", "out", "features", "threads", "bvh", "gif"}),
            switches, "transfer");
  set_torch_threads(static_cast<int>(parse_long(args.get("threads", "0"), "--threads")));
  if (args.has("relative") && args.has("absolute"))
    throw Error(ErrorCode::kInvalidArgument, "--relative", "give --relative or --absolute, not both");
  if (!args.all("region").empty() || args.has("scale"))
    throw Error(ErrorCode::kInvalidArgument, "--region", "transfer names every region from the source motion");
  RunSampler sampler(args.require("run"), args.positional());
  const std::string path = args.require("from");
  MotionFile src = read_motion_file(path, sampler.skeleton(), args.get("preset", "bandai"));
  const TransferMode mode = args.has("relative") ? TransferMode::kRelative : TransferMode::kAbsolute;
  std::string source_prompt = args.get("from-prompt", src.caption.value_or(""));
  const EffortRequest q = request_from_args(args);
  warn_unknown_words(sampler.unknown_words(q.prompt), "--prompt");
  if (mode == TransferMode::kRelative)
    warn_unknown_words(sampler.unknown_words(source_prompt),
                       args.has("from-prompt") ? "--from-prompt" : "the source's caption");
  Transfer t = plan_transfer(sampler, q, src.features, mode, source_prompt);
  SampleResult s = sampler.generate(t.request);
  write_motion_outputs(args, s.joints, s.features, sampler.skeleton());
  std::printf("effort of %s (%s, %zu frames)%s onto \"%s\" (%d frames):\n", path.c_str(), src.kind.c_str(),
              src.features.shape[0],
              mode == TransferMode::kRelative ? (" relative to \"" + source_prompt + "\"").c_str() : "",
              t.request.prompt.c_str(), t.request.frames);
  std::printf("%-12s %10s %10s", "region", "src peak", "src coll");
  if (t.source_typical) std::printf(" %10s %10s", "src usual", "new usual");
  std::printf(" %10s %10s %10s %10s\n", "asked peak", "got peak", "asked coll", "got coll");
  for (size_t k = 0; k < s.measured.regions.size(); ++k) {
    std::printf("%-12s %10.4f %10.3f", s.measured.regions[k].name.c_str(), t.source.regions[k].peak,
                t.source.regions[k].collective);
    if (t.source_typical)
      std::printf(" %10.4f %10.4f", t.source_typical->regions[k].peak, t.target_typical->regions[k].peak);
    std::printf(" %10.4f %10.4f %10.3f %10.3f\n", s.requested.regions[k].peak, s.measured.regions[k].peak,
                s.requested.regions[k].collective, s.measured.regions[k].collective);
  }
  if (args.has("json"))
    std::printf("%s\n", dump_json(Json{{"source", t.source.to_json()},
                                       {"requested", s.requested.to_json()},
                                       {"measured", s.measured.to_json()}})
                            .c_str());
  log::info("wrote ", args.get("out"), ": ", s.joints.frames, " frames x ", s.joints.joints, " joints at ", kEffortFps,
            " fps");
  return 0;
}

}  // namespace
EFFORT_COMMAND(
    "transfer", "generate a prompt's content with the per-region effort of another motion",
    std::string("effort transfer --run DIR --from SRC.(npy|bvh) [--preset bandai] [--absolute | --relative "
                "[--from-prompt TEXT]]\n"
                "       --prompt TEXT [--frames N] [--seed 0] [--steps N] [--effort-term W] --out J.npy [--features "
                "F.npy] [--bvh M.bvh] [--gif M.gif] [--json]\n\n"
                "  --absolute (default): each region's peak and per-frame collective effort are the source's.\n"
                "  --relative: each region's effort over the run's plain motion of the source's caption (the "
                "clip's own, or --from-prompt),\n"
                "  times the run's plain motion of --prompt (both sampled with the same seed, steps and length)."),
    run_transfer);
}  // namespace effort::cli
