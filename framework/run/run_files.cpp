#include "framework/run/run_files.h"

#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/log.h"
#include "framework/core/plugin_library.h"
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
  // The plugin libraries the run was trained with, by content: a rebuilt one is told apart.
  YAML::Emitter out;
  out << YAML::BeginSeq;
  if (const YAML::Node libs = cfg.at("plugins"); libs.IsSequence())
    for (const auto& l : libs) {
      const std::string path = l.as<std::string>();
      out << YAML::BeginMap << YAML::Key << "path" << YAML::Value << path << YAML::Key << "sha256" << YAML::Value
          << file_sha256(path) << YAML::EndMap;
    }
  out << YAML::EndSeq;
  write_file_atomic(run_dir + "/plugins.yaml", std::string(out.c_str()) + "\n");
}

void check_run_plugins(const std::string& run_dir) {
  const std::string path = run_dir + "/plugins.yaml";
  if (!fs::exists(path)) return;  // a run from before plugin libraries were recorded
  const YAML::Node libs = YAML::Load(read_file(path));
  if (!libs.IsSequence()) throw Error(ErrorCode::kConfig, path, "must be a list of {path, sha256}");
  for (const auto& l : libs) {
    const std::string lib = l["path"].as<std::string>(""), digest = l["sha256"].as<std::string>("");
    if (!fs::is_regular_file(lib))
      throw Error(ErrorCode::kNotFound, path,
                  "the run was trained with plugin library " + lib + ", which is missing: build or copy it back there");
    const std::string now = file_sha256(lib);
    if (now != digest)
      log::warn("plugin library ", lib, " has changed since the run was trained (sha256 ", digest.substr(0, 12),
                " then, ", now.substr(0, 12), " now): its plugins may not be those the weights were trained with");
  }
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
