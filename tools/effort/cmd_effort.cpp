// effort effort J.npy: the paper's effort metrics (Eq. 1-4) per region.
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/speed_augment.h"
#include "tools/effort/command.h"

namespace effort::cli {
namespace {

int run_effort(const std::vector<std::string>& argv) {
  Args args(argv, {"grouping", "fps", "skeleton"}, {"json"}, "effort");
  std::string path = args.positional_at(0, "a joints .npy file (T x 22 x 3)");
  const SkeletonDef& sk = SkeletonDef::builtin(args.get("skeleton", "smpl22"));
  const Grouping& g = args.has("grouping") ? sk.grouping(args.get("grouping")) : sk.effort_regions();
  Joints j = joints_from_array(read_npy(path), path, sk.num_joints());
  double fps = args.has("fps") ? parse_double(args.get("fps"), "--fps") : double(kEffortFps);
  if (!(fps > 0) || fps > 1000) throw Error(ErrorCode::kInvalidArgument, "effort", "--fps must be in (0, 1000]");
  j = resample(j, fps, kEffortFps);
  EffortTable t = compute_effort(j, g, kEffortFps);
  if (args.has("json"))
    std::printf("%s\n", dump_json(t.to_json()).c_str());
  else
    std::printf("%s: %d frames at %d fps, grouping %s\n%s", path.c_str(), t.frames, kEffortFps, g.name.c_str(),
                t.to_text().c_str());
  return 0;
}

}  // namespace
EFFORT_COMMAND("effort", "peak and collective effort per region of a joints .npy (20 fps)",
               "effort effort J.npy [--skeleton smpl22] [--grouping NAME (default: the skeleton's effort regions)] "
               "[--fps N] [--json]",
               run_effort);
}  // namespace effort::cli
