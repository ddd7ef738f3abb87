#pragma once
// The CLI's spelling of a generation request: one flag set, one set of defaults, shared by
// `effort sample` and `effort client generate`.
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_request.h"
#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"
#include "tools/effort/command.h"

namespace effort::cli {

/// The request's flags that take a value (--prompt, --frames, --seed, --steps, --guidance,
/// --effort-guidance, --effort-term, --scale, --region) and its switches (--allow-extrapolation).
const std::set<std::string>& request_value_flags();
const std::set<std::string>& request_switches();
/// `base` with the request's flags added.
std::set<std::string> with_request_flags(std::set<std::string> base);
/// The request those flags state; a flag not given is left unset (the run's default: --frames
/// 0 = the run's default length, 120 for every shipped experiment). `prompt_optional`: no
/// --prompt leaves it empty (an edit takes the clip's caption) instead of an error.
EffortRequest request_from_args(const Args& args, bool prompt_optional = false);
/// The usage text of those flags.
inline constexpr const char* kRequestUsage =
    "--prompt TEXT [--frames 120] [--seed 0] [--steps N] [--guidance W] [--effort-guidance W] [--effort-term W] "
    "[--scale S]\n"
    "       [--region R=0|S|peak:P,collective:C ...] [--allow-extrapolation]";

/// "--region NAME=0", "NAME=1.3" (a scale) or "NAME=peak:0.03,collective:2.5" (absolute); what
/// the values may be is resolve_request's business.
std::pair<std::string, RegionTarget> parse_region(const std::string& spec);

/// Writes a generated motion where the command's flags say: the joints to --out, and where given
/// the features to --features, a BVH to --bvh and a GIF to --gif.
void write_motion_outputs(const Args& args, const Joints& joints, const NdArray& features, const SkeletonDef& skeleton);

/// The requested-against-measured table both commands print, with how each metric was asked for
/// (scale, absolute, still, held at the reference motion, or the overall scale).
void print_requested_and_measured(const EffortTable& requested, const EffortTable& measured, const AskedTable& asked);

/// Warns, naming each one, about the prompt's words the model's text encoder does not know
/// (`what` says whose prompt: "--prompt", "--from-prompt"); nothing when there are none.
void warn_unknown_words(const std::vector<std::string>& words, const std::string& what);

}  // namespace effort::cli
