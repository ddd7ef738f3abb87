// effort motion export J.npy [--bvh M.bvh] [--gif M.gif]: files a person can open.
#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"
#include "framework/motion/bvh_export.h"
#include "framework/motion/gif_render.h"
#include "tools/effort/command.h"

namespace effort::cli {
namespace {

int run_export(const std::vector<std::string>& argv) {
  Args args(argv, {"bvh", "gif", "fps"}, {}, "motion export");
  std::string path = args.positional_at(0, "a joints .npy file (T x 22 x 3)");
  const SkeletonDef& sk = SkeletonDef::builtin();
  Joints j = joints_from_array(read_npy(path), path, sk.num_joints());
  if (!args.has("bvh") && !args.has("gif"))
    throw Error(ErrorCode::kInvalidArgument, "motion export", "give --bvh and/or --gif");
  double fps = parse_double(args.get("fps", "20"), "--fps");
  if (!(fps > 0) || fps > 1000) throw Error(ErrorCode::kInvalidArgument, "motion export", "--fps must be in (0, 1000]");
  if (args.has("bvh")) {
    write_bvh(args.get("bvh"), j, sk, fps);
    log::info("wrote ", args.get("bvh"));
  }
  if (args.has("gif")) {
    GifOptions o;
    o.fps = fps;
    write_gif(args.get("gif"), j, sk, o);
    log::info("wrote ", args.get("gif"));
  }
  return 0;
}

}  // namespace
EFFORT_COMMAND("motion export", "joints .npy -> BVH (SMPL-22, IK rotations) and/or an animated stick-figure GIF",
               "effort motion export J.npy [--bvh M.bvh] [--gif M.gif] [--fps 20]", run_export);
}  // namespace effort::cli
