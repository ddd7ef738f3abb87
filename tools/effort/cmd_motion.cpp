// effort motion fk | features | joints: BVH import and the HumanML3D representation.
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/motion/bvh.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/retarget.h"
#include "tools/effort/command.h"

namespace effort::cli {
namespace {

int run_fk(const std::vector<std::string>& argv) {
  Args args(argv, {"preset", "out", "skeleton"}, {}, "motion fk");
  std::string path = args.positional_at(0, "a BVH file");
  const SkeletonDef& sk = SkeletonDef::builtin(args.get("skeleton", "smpl22"));
  Bvh bvh = read_bvh(path);
  Joints j = bvh_to_skeleton(bvh, args.get("preset", "bandai"), sk);
  std::string out = args.require("out");
  write_npy(out, to_array(j));
  log::info("wrote ", out, ": ", j.frames, " frames x ", j.joints, " joints at ", bvh.fps(), " fps (metres, Y up)");
  return 0;
}

int run_features(const std::vector<std::string>& argv) {
  Args args(argv, {"out", "skeleton"}, {"no-retarget"}, "motion features");
  std::string path = args.positional_at(0, "a joints .npy file (T x 22 x 3)");
  const SkeletonDef& sk = SkeletonDef::builtin(args.get("skeleton", "smpl22"));
  Joints j = joints_from_array(read_npy(path), path, sk.num_joints());
  hml::FeatureOptions opt;
  opt.retarget = !args.has("no-retarget");
  hml::Features f = hml::extract_features(j, sk, opt);
  std::string out = args.require("out");
  write_npy(out, f.features);
  log::info("wrote ", out, ": ", f.features.shape_str(), " HumanML3D features");
  return 0;
}

int run_joints(const std::vector<std::string>& argv) {
  Args args(argv, {"out"}, {}, "motion joints");
  std::string path = args.positional_at(0, "a features .npy file (T x 263)");
  NdArray f = read_npy(path);
  hml::check_features(f, path);
  Joints j = hml::recover_from_ric(f);
  std::string out = args.require("out");
  write_npy(out, to_array(j));
  log::info("wrote ", out, ": ", j.frames, " frames x ", j.joints, " joints");
  return 0;
}

}  // namespace
EFFORT_COMMAND("motion fk", "BVH -> SMPL-22 world positions (metres, Y up, file frame rate)",
               "effort motion fk FILE.bvh --preset bandai|cmu|PRESET.yaml --out J.npy", run_fk);
EFFORT_COMMAND("motion features", "joints (T x 22 x 3, 20 fps) -> HumanML3D 263-dim features (T-1 rows)",
               "effort motion features J.npy --out F.npy [--no-retarget]", run_features);
EFFORT_COMMAND("motion joints", "HumanML3D features -> joint positions (recover_from_ric)",
               "effort motion joints F.npy --out J.npy", run_joints);
}  // namespace effort::cli
