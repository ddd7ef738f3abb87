#include "framework/run/run_files.h"

#include <filesystem>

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
    fs::copy_file(root + "/baseline_effort.yaml", run_dir + "/baseline_effort.yaml", fs::copy_options::overwrite_existing, ec);
  write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));
}

}  // namespace effort
