#include "tools/effort/request_flags.h"

#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/motion/bvh_export.h"
#include "framework/motion/gif_render.h"
#include "framework/motion/npy.h"

namespace effort::cli {

const std::set<std::string>& request_value_flags() {
  static const std::set<std::string> f{"prompt",          "frames",      "seed",  "steps", "guidance",
                                       "effort-guidance", "effort-term", "scale", "region"};
  return f;
}

const std::set<std::string>& request_switches() {
  static const std::set<std::string> f{"allow-extrapolation"};
  return f;
}

std::set<std::string> with_request_flags(std::set<std::string> base) {
  base.insert(request_value_flags().begin(), request_value_flags().end());
  return base;
}

namespace {
std::optional<double> optional_number(const Args& args, const std::string& name) {
  if (!args.has(name)) return std::nullopt;
  return parse_double(args.get(name), "--" + name);
}
}  // namespace

EffortRequest request_from_args(const Args& args, bool prompt_optional) {
  EffortRequest q;
  q.prompt = prompt_optional ? args.get("prompt") : args.require("prompt");
  q.frames = static_cast<int>(parse_long(args.get("frames", "0"), "--frames"));
  q.seed = static_cast<uint64_t>(parse_long(args.get("seed", "0"), "--seed"));
  q.steps = static_cast<int>(parse_long(args.get("steps", "0"), "--steps"));
  q.guidance = optional_number(args, "guidance");
  q.effort_guidance = optional_number(args, "effort-guidance");
  q.effort_term = optional_number(args, "effort-term");
  q.scale = optional_number(args, "scale");
  for (const auto& spec : args.all("region")) q.regions.push_back(parse_region(spec));
  q.allow_extrapolation = args.has("allow-extrapolation");
  return q;
}

/// "--region NAME=0", "NAME=1.3" (a scale) or "NAME=peak:0.03,collective:2.5" (absolute): the
/// CLI's spelling of a RegionTarget; what the values may be is resolve_request's business.
std::pair<std::string, RegionTarget> parse_region(const std::string& spec) {
  auto eq = spec.find('=');
  if (eq == std::string::npos)
    throw Error(ErrorCode::kInvalidArgument, "--region", "expected NAME=VALUE, got '" + spec + "'");
  std::string name = trim(spec.substr(0, eq)), value = trim(spec.substr(eq + 1));
  RegionTarget t;
  if (value.find(':') == std::string::npos) {
    t.scale = parse_double(value, "--region " + name);
    return {name, t};
  }
  for (const auto& part : split(value, ',')) {
    auto colon = part.find(':');
    if (colon == std::string::npos)
      throw Error(ErrorCode::kInvalidArgument, "--region", "expected peak:V,collective:V in '" + spec + "'");
    std::string key = trim(part.substr(0, colon));
    double v = parse_double(part.substr(colon + 1), "--region " + name + " " + key);
    if (key == "peak")
      t.peak = v;
    else if (key == "collective")
      t.collective = v;
    else
      throw Error(ErrorCode::kInvalidArgument, "--region", "unknown metric '" + key + "' (peak, collective)");
  }
  return {name, t};
}

void print_requested_and_measured(const EffortTable& requested, const EffortTable& measured, const AskedTable& asked) {
  auto how = [&](size_t g, int m) { return g < asked.size() ? asked_name(asked[g][m]) : "-"; };
  std::printf("%-14s %9s %12s %12s %9s %12s %12s\n", "region", "peak as", "peak req", "peak got", "coll as", "coll req",
              "coll got");
  for (size_t g = 0; g < measured.regions.size() && g < requested.regions.size(); ++g)
    std::printf("%-14s %9s %12.5f %12.5f %9s %12.4f %12.4f\n", measured.regions[g].name.c_str(), how(g, 0),
                requested.regions[g].peak, measured.regions[g].peak, how(g, 1), requested.regions[g].collective,
                measured.regions[g].collective);
  std::printf(
      "(as: scale / absolute = what the request named; still = named 0; held = not named, held at the same request\n"
      " without its named targets under the effort term; overall = not named, the request's overall scale of "
      "typical)\n");
}

void write_motion_outputs(const Args& args, const Joints& joints, const NdArray& features,
                          const SkeletonDef& skeleton) {
  write_npy(args.require("out"), to_array(joints));
  if (args.has("features")) write_npy(args.get("features"), features);
  if (args.has("bvh")) write_bvh(args.get("bvh"), joints, skeleton);
  if (args.has("gif")) write_gif(args.get("gif"), joints, skeleton);
}

void warn_unknown_words(const std::vector<std::string>& words, const std::string& what) {
  if (words.empty()) return;
  std::string list;
  for (const auto& w : words) list += (list.empty() ? "\"" : ", \"") + w + "\"";
  log::warn(what, ": the model's text encoder does not know ", list,
            " (each is read as one unknown token, so the motion cannot follow it); `effort text vocab --run DIR` "
            "lists the words it knows");
}

}  // namespace effort::cli
