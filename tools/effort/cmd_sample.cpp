// effort sample --run DIR --prompt TEXT --frames N [--scale S] [--region R=...] --out J.npy
#include <cstdio>
#include <optional>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/motion/bvh_export.h"
#include "framework/motion/gif_render.h"
#include "framework/motion/npy.h"
#include "framework/sampling/run_sampler.h"
#include "tools/effort/command.h"
#include "tools/effort/region_flags.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

std::optional<double> optional_number(const Args& args, const std::string& name) {
  if (!args.has(name)) return std::nullopt;
  return parse_double(args.get(name), "--" + name);
}

int run_sample(const std::vector<std::string>& argv) {
  Args args(argv, {"run", "prompt", "frames", "seed", "scale", "region", "steps", "guidance", "effort-guidance", "effort-term", "out", "features", "threads", "bvh", "gif"}, {"json", "allow-extrapolation"},
            "sample");
  set_torch_threads(static_cast<int>(parse_long(args.get("threads", "0"), "--threads")));
  RunSampler sampler(args.require("run"));
  EffortRequest q;
  q.prompt = args.require("prompt");
  q.frames = static_cast<int>(parse_long(args.get("frames", "120"), "--frames"));
  q.seed = static_cast<uint64_t>(parse_long(args.get("seed", "0"), "--seed"));
  q.steps = static_cast<int>(parse_long(args.get("steps", "0"), "--steps"));
  q.guidance = optional_number(args, "guidance");
  q.effort_guidance = optional_number(args, "effort-guidance");
  q.effort_term = optional_number(args, "effort-term");
  q.scale = optional_number(args, "scale");
  for (const auto& spec : args.all("region")) q.regions.push_back(parse_region(spec));
  q.allow_extrapolation = args.has("allow-extrapolation");
  SampleRequest r = resolve_request(q, sampler.limits(), sampler.normaliser());
  SampleResult s = sampler.generate(r);
  std::string out = args.require("out");
  write_npy(out, to_array(s.joints));
  if (args.has("features")) write_npy(args.get("features"), s.features);
  if (args.has("bvh")) write_bvh(args.get("bvh"), s.joints, SkeletonDef::builtin());
  if (args.has("gif")) write_gif(args.get("gif"), s.joints, SkeletonDef::builtin());
  print_requested_and_measured(s.requested, s.measured, s.asked);
  if (args.has("json")) std::printf("%s\n", s.measured.to_json().c_str());
  log::info("wrote ", out, ": ", s.joints.frames, " frames x 22 joints at 20 fps");
  return 0;
}

}  // namespace
EFFORT_COMMAND("sample", "generate a motion from a trained run with per-region effort control",
               "effort sample --run DIR --prompt TEXT [--frames 120] [--seed 0] [--scale 1.0] "
               "[--region left_upper=peak:0.03,collective:2.5] [--region right_upper=0] [--steps 50] [--guidance 7.5] [--effort-guidance 0] [--effort-term 0] "
               "--out J.npy [--features F.npy] [--bvh M.bvh] [--gif M.gif] [--json] [--allow-extrapolation]\n\n"
               "  An effort past 1.5x the largest the run's training data holds for a region (effort_range.yaml) is refused,\n"
               "  naming the region, the value and the range, unless --allow-extrapolation is given.",
               run_sample);
}  // namespace effort::cli
