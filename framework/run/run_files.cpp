#include "framework/run/run_files.h"

#include <filesystem>

#include "framework/core/file_io.h"
#include "framework/core/resources.h"
#include "framework/motion/npy.h"

namespace fs = std::filesystem;

namespace effort {

void write_run_files(const Config& cfg, const std::string& run_dir, const Dataset& train) {
  write_npy(run_dir + "/Mean.npy", train.mean());
  write_npy(run_dir + "/Std.npy", train.std());
  write_file_atomic(run_dir + "/skeleton.yaml", resources::get("framework/motion/skeletons/smpl22.yaml"));
  std::string root = cfg.at("data.root").as<std::string>();
  std::error_code ec;
  if (fs::exists(root + "/baseline_effort.yaml"))
    fs::copy_file(root + "/baseline_effort.yaml", run_dir + "/baseline_effort.yaml",
                  fs::copy_options::overwrite_existing, ec);
  write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));
}

SkeletonDef run_skeleton(const std::string& run_dir) {
  const std::string path = run_dir + "/skeleton.yaml";
  if (!fs::exists(path)) return SkeletonDef::builtin();  // runs from before the file was written
  SkeletonDef s = SkeletonDef::load_file(path);
  // A run written before skeletons named their effort grouping: its built-in namesake's.
  if (s.effort_grouping.empty() && resources::has("framework/motion/skeletons/" + s.name + ".yaml")) {
    const SkeletonDef& b = SkeletonDef::builtin(s.name);
    if (s.groupings.count(b.effort_grouping)) s.effort_grouping = b.effort_grouping;
    s.title = b.title;
  }
  return s;
}

}  // namespace effort
