// effort sample --run DIR --prompt TEXT --frames N [--scale S] [--region R=...] --out J.npy
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/motion/bvh_export.h"
#include "framework/motion/gif_render.h"
#include "framework/motion/npy.h"
#include "framework/train/run_sampler.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

/// Applies "--region NAME=0", "NAME=1.3" (a scale) or "NAME=peak:0.03,collective:2.5" (absolute).
void apply_region(const std::string& spec, const EffortNormaliser& norm, int frames, std::vector<float>& rel) {
  auto eq = spec.find('=');
  if (eq == std::string::npos) throw Error(ErrorCode::kInvalidArgument, "--region", "expected NAME=VALUE, got '" + spec + "'");
  std::string name = trim(spec.substr(0, eq)), value = trim(spec.substr(eq + 1));
  size_t g = norm.regions.size();
  for (size_t k = 0; k < norm.regions.size(); ++k)
    if (norm.regions[k] == name) g = k;
  if (g == norm.regions.size())
    throw Error(ErrorCode::kInvalidArgument, "--region", "unknown region '" + name + "'" + did_you_mean(name, norm.regions) +
                                                             " (regions: " + join(norm.regions, ", ") + ")");
  if (value.find(':') == std::string::npos) {
    double s = parse_double(value, "--region " + name);
    if (s < 0 || s > 100) throw Error(ErrorCode::kInvalidArgument, "--region", name + ": scale must be in [0, 100]");
    rel[2 * g] = static_cast<float>(s);
    rel[2 * g + 1] = static_cast<float>(s);
    return;
  }
  for (const auto& part : split(value, ',')) {
    auto colon = part.find(':');
    if (colon == std::string::npos) throw Error(ErrorCode::kInvalidArgument, "--region", "expected peak:V,collective:V in '" + spec + "'");
    std::string key = trim(part.substr(0, colon));
    double v = parse_double(part.substr(colon + 1), "--region " + name + " " + key);
    if (v < 0) throw Error(ErrorCode::kInvalidArgument, "--region", name + ": " + key + " must be >= 0");
    if (key == "peak") rel[2 * g] = static_cast<float>(v / norm.peak[g]);
    else if (key == "collective") rel[2 * g + 1] = static_cast<float>(v / (norm.collective_per_frame[g] * std::max(1, frames - 1)));
    else throw Error(ErrorCode::kInvalidArgument, "--region", "unknown metric '" + key + "' (peak, collective)");
  }
}

// --NAME as a number in [lo, hi] (NaN refused), `fallback` when not given.
double number_option(const Args& args, const std::string& name, double fallback, int lo, int hi) {
  const double v = args.has(name) ? parse_double(args.get(name), "--" + name) : fallback;
  if (!(v >= lo && v <= hi))
    throw Error(ErrorCode::kInvalidArgument, "sample", "--" + name + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

int run_sample(const std::vector<std::string>& argv) {
  Args args(argv, {"run", "prompt", "frames", "seed", "scale", "region", "steps", "guidance", "effort-guidance", "out", "features", "threads", "bvh", "gif"}, {"json"},
            "sample");
  set_torch_threads(static_cast<int>(parse_long(args.get("threads", "0"), "--threads")));
  RunSampler sampler(args.require("run"));
  SampleRequest r;
  r.prompt = args.require("prompt");
  if (r.prompt.size() > 1000) throw Error(ErrorCode::kInvalidArgument, "sample", "--prompt is longer than 1000 characters");
  r.frames = static_cast<int>(parse_long(args.get("frames", "120"), "--frames"));
  r.seed = static_cast<uint64_t>(parse_long(args.get("seed", "0"), "--seed"));
  r.steps = static_cast<int>(parse_long(args.get("steps", std::to_string(sampler.config().at("sampling.steps").as<long>())), "--steps"));
  const Config& cfg = sampler.config();
  r.guidance = number_option(args, "guidance", cfg.at("sampling.guidance").as<double>(), 0, 100);
  r.effort_guidance = number_option(args, "effort-guidance", cfg.at("sampling.effort_guidance").as<double>(), 0, 20);
  const double scale = number_option(args, "scale", 1, 0, 100);
  const auto& norm = sampler.normaliser();
  r.effort.assign(2 * norm.regions.size(), static_cast<float>(scale));
  for (const auto& spec : args.all("region")) apply_region(spec, norm, r.frames, r.effort);
  SampleResult s = sampler.generate(r);
  std::string out = args.require("out");
  write_npy(out, to_array(s.joints));
  if (args.has("features")) write_npy(args.get("features"), s.features);
  if (args.has("bvh")) write_bvh(args.get("bvh"), s.joints, SkeletonDef::builtin());
  if (args.has("gif")) write_gif(args.get("gif"), s.joints, SkeletonDef::builtin());
  std::printf("%-14s %12s %12s %12s %12s\n", "region", "peak req", "peak got", "coll req", "coll got");
  for (size_t g = 0; g < s.measured.regions.size(); ++g)
    std::printf("%-14s %12.5f %12.5f %12.4f %12.4f\n", s.measured.regions[g].name.c_str(), s.requested.regions[g].peak,
                s.measured.regions[g].peak, s.requested.regions[g].collective, s.measured.regions[g].collective);
  if (args.has("json")) std::printf("%s\n", s.measured.to_json().c_str());
  log::info("wrote ", out, ": ", s.joints.frames, " frames x 22 joints at 20 fps");
  return 0;
}

}  // namespace
EFFORT_COMMAND("sample", "generate a motion from a trained run with per-region effort control",
               "effort sample --run DIR --prompt TEXT [--frames 120] [--seed 0] [--scale 1.0] "
               "[--region left_upper=peak:0.03,collective:2.5] [--region right_upper=0] [--steps 50] [--guidance 7.5] [--effort-guidance 0] "
               "--out J.npy [--features F.npy] [--bvh M.bvh] [--gif M.gif] [--json]",
               run_sample);
}  // namespace effort::cli
