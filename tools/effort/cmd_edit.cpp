// effort edit --run DIR --motion IN.(npy|bvh) [--prompt TEXT] [--region R=S ...] [--strength 0..1]
//             [--keep-unnamed] --out OUT.npy [--bvh M.bvh] [--gif M.gif] [--side-by-side BOTH.gif]
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/motion/gif_render.h"
#include "framework/motion/motion_file.h"
#include "framework/sampling/motion_edit.h"
#include "tools/effort/command.h"
#include "tools/effort/request_flags.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

int run_edit(const std::vector<std::string>& argv) {
  std::set<std::string> switches = request_switches();
  switches.insert({"json", "keep-unnamed"});
  Args args(argv,
            with_request_flags(
                {"run", "motion", "preset", "strength", "out", "features", "threads", "bvh", "gif", "side-by-side"}),
            switches, "edit");
  set_torch_threads(static_cast<int>(parse_long(args.get("threads", "0"), "--threads")));
  args.require("out");
  if (args.has("frames"))
    throw Error(ErrorCode::kInvalidArgument, "--frames",
                "an edit has the motion's own length (cut to the VAE's multiple)");
  RunSampler sampler(args.require("run"), args.positional());
  const std::string path = args.require("motion");
  MotionFile in = read_motion_file(path, sampler.skeleton(), args.get("preset", "bandai"));
  EffortRequest q = request_from_args(args, /*prompt_optional=*/true);
  if (q.prompt.empty()) {
    if (!in.caption)
      throw Error(ErrorCode::kInvalidArgument, "--prompt",
                  path + " has no caption beside it (ROOT/texts/ID.txt): give the motion's text with --prompt");
    q.prompt = *in.caption;
    log::info("prompt from the clip's caption: \"", q.prompt, "\"");
  }
  warn_unknown_words(sampler.unknown_words(q.prompt), args.has("prompt") ? "--prompt" : "the clip's caption");
  EditOptions e;
  e.strength = parse_double(args.get("strength", "0.5"), "--strength");
  check_edit_options(e, "--strength");
  e.keep_unnamed = args.has("keep-unnamed");
  const EditOutcome o = edit_motion(sampler, sampler.resolve_edit(q, in.features), in.features, e);
  const SampleRequest& r = o.request;
  const SampleResult& s = o.edited;
  if (static_cast<size_t>(r.frames) < in.features.shape[0])
    log::info("edit of the first ", r.frames, " of ", in.features.shape[0], " frames (the VAE takes a multiple of ",
              sampler.limits().frame_multiple, ")");
  const std::string out = args.require("out");
  write_motion_outputs(args, s.joints, s.features, sampler.skeleton());
  if (args.has("side-by-side")) {
    GifOptions g;
    g.size = 384;
    write_file_atomic(args.get("side-by-side"), render_side_by_side(o.input, s.joints, sampler.skeleton(), g));
    log::info("wrote ", args.get("side-by-side"), ": the input (as the model reads it) left, the edit right");
  }
  const EffortTable& own = o.input_effort;
  std::printf("input (%s, %d frames):\n", in.kind.c_str(), r.frames);
  print_requested_and_measured(own, own, AskedTable(r.effort.size(), {Asked::kAbsolute, Asked::kAbsolute}));
  std::printf("edited (strength %.2f%s):\n", e.strength, e.keep_unnamed ? ", unnamed regions kept" : "");
  print_requested_and_measured(s.requested, s.measured, s.asked);
  const double moved = o.untouched_m, vae = o.reconstruction_m;
  std::printf(
      "regions not named: their joints are %.4f m from the input on average (the VAE's own reconstruction: "
      "%.4f m)\n",
      moved, vae);
  std::printf("foot skating: %.5f m/frame (the VAE's own reconstruction: %.5f m/frame)\n", o.skate,
              o.reconstruction_skate);
  if (args.has("json"))
    std::printf("%s\n", dump_json(Json{{"input", own.to_json()},
                                       {"edited", s.measured.to_json()},
                                       {"requested", s.requested.to_json()},
                                       {"untouched_distance_m", json_number(moved)},
                                       {"reconstruction_distance_m", json_number(vae)},
                                       {"foot_skate", json_number(o.skate)},
                                       {"reconstruction_foot_skate", json_number(o.reconstruction_skate)}})
                            .c_str());
  log::info("wrote ", out, ": ", s.joints.frames, " frames x ", s.joints.joints, " joints at ", kEffortFps, " fps");
  return 0;
}

}  // namespace
EFFORT_COMMAND(
    "edit", "edit a given motion's effort region by region (the rest held, or left to the model)",
    std::string("effort edit --run DIR --motion IN.(npy|bvh) [--preset bandai] ") + kRequestUsage +
        "\n       [--strength 0.5] [--keep-unnamed] --out J.npy [--features F.npy] [--bvh M.bvh] [--gif M.gif]"
        "\n       [--side-by-side BOTH.gif] [--json]"
        " [--threads N] [sampling.KEY=VALUE ...]\n\n"
        "  The motion is encoded by the run's VAE, noised to --strength (0: its reconstruction; 1: sampled afresh)\n"
        "  and denoised under the request. A region's scale is of the input's own effort (left_upper=2: twice what\n"
        "  the left arm does in it); what is not named asks the input's own effort. --keep-unnamed holds the latent\n"
        "  groups of the regions not named at the noised input (latent group g is effort region g); a root edit\n"
        "  frees the legs that carry it. Under the effort term the edit's foot skating is pulled under\n"
        "  sampling.edit_skate_ceiling (default 1) times its reconstruction's. The prompt defaults to the clip's\n"
        "  caption where the file sits in a prepared dataset (ROOT/new_joint_vecs/ID.npy).",
    run_edit);
}  // namespace effort::cli
