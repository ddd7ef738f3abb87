#include "framework/motion/retarget.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/strings.h"
#include "framework/motion/npy.h"

namespace effort {

namespace {

int bvh_joint(const Bvh& bvh, const std::string& name, const std::string& where, const std::string& target) {
  int i = bvh.find(name);
  if (i < 0)
    throw Error(ErrorCode::kInvalidArgument, where,
                "preset maps '" + target + "' to BVH joint '" + name + "', which the file does not have" +
                    did_you_mean(name, bvh.names()) + " (file joints: " + join(bvh.names(), ", ") + ")");
  return i;
}

}  // namespace

RetargetMap RetargetMap::resolve(const std::string& yaml, const std::string& source, const SkeletonDef& target,
                                 const Bvh& bvh) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    throw Error(ErrorCode::kInvalidArgument, source + ":" + std::to_string(e.mark.line + 1),
                "malformed YAML: " + e.msg);
  }
  if (!root.IsMap() || !root["joints"] || !root["joints"].IsMap())
    throw Error(ErrorCode::kInvalidArgument, source, "a retarget preset needs a 'joints:' mapping");
  RetargetMap m;
  m.name = root["name"] ? root["name"].as<std::string>() : source;
  m.scale = root["scale"] ? root["scale"].as<double>() : 1.0;
  if (!(m.scale > 0)) throw Error(ErrorCode::kInvalidArgument, source, "scale must be positive");
  std::string up = root["up"] ? root["up"].as<std::string>() : "y";
  if (up != "y" && up != "z")
    throw Error(ErrorCode::kInvalidArgument, source, "up must be 'y' or 'z', got '" + up + "'");
  m.z_up = up == "z";
  m.picks.resize(target.joints.size());
  std::vector<bool> seen(target.joints.size(), false);
  YAML::Node js = root["joints"];
  for (auto it = js.begin(); it != js.end(); ++it) {
    std::string tname = it->first.as<std::string>();
    std::string where = source + ":" + std::to_string(it->first.Mark().line + 1);
    int ti = -1;
    for (size_t k = 0; k < target.joints.size(); ++k)
      if (target.joints[k] == tname) ti = static_cast<int>(k);
    if (ti < 0)
      throw Error(ErrorCode::kInvalidArgument, where,
                  "unknown " + target.name + " joint '" + tname + "' in preset" + did_you_mean(tname, target.joints));
    Pick p;
    if (it->second.IsScalar()) {
      p.a = p.b = bvh_joint(bvh, it->second.as<std::string>(), where, tname);
    } else if (it->second.IsMap() && it->second["between"]) {
      auto pair = it->second["between"].as<std::vector<std::string>>();
      if (pair.size() != 2) throw Error(ErrorCode::kInvalidArgument, where, "'between' needs two BVH joints");
      p.a = bvh_joint(bvh, pair[0], where, tname);
      p.b = bvh_joint(bvh, pair[1], where, tname);
      p.t = it->second["t"] ? it->second["t"].as<double>() : 0.5;
    } else {
      throw Error(ErrorCode::kInvalidArgument, where,
                  "joint '" + tname + "' must map to a BVH joint name or {between: [A, B], t: 0.5}");
    }
    m.picks[ti] = p;
    seen[ti] = true;
  }
  for (size_t k = 0; k < seen.size(); ++k)
    if (!seen[k])
      throw Error(ErrorCode::kInvalidArgument, source,
                  "preset does not map " + target.name + " joint '" + target.joints[k] + "'");
  return m;
}

Joints RetargetMap::apply(const Joints& w) const {
  Joints out(w.frames, static_cast<int>(picks.size()));
  for (int t = 0; t < w.frames; ++t)
    for (size_t j = 0; j < picks.size(); ++j) {
      Vec3 p = lerp(w.at(t, picks[j].a), w.at(t, picks[j].b), picks[j].t) * scale;
      out.at(t, static_cast<int>(j)) = z_up ? Vec3{p.x, p.z, -p.y} : p;
    }
  return out;
}

std::string preset_yaml(const std::string& name_or_path, std::string* source) {
  auto& reg = Registry<RetargetPreset>::instance();
  if (reg.find(name_or_path)) {
    auto preset = reg.create(name_or_path, ConfigNode::standalone("{}"));
    if (source) *source = preset->source();
    return preset->yaml();
  }
  std::error_code ec;
  if (std::filesystem::exists(name_or_path, ec)) {
    if (source) *source = name_or_path;
    return read_file(name_or_path);
  }
  throw Error(ErrorCode::kNotFound, "",
              "unknown BVH preset '" + name_or_path + "'" + did_you_mean(name_or_path, reg.names()) +
                  " (built in: " + join(reg.names(), ", ") + "; or give a path to a preset YAML file)");
}

Joints bvh_to_skeleton(const Bvh& bvh, const std::string& preset, const SkeletonDef& target) {
  std::string source;
  std::string yaml = preset_yaml(preset, &source);
  return RetargetMap::resolve(yaml, source, target, bvh).apply(bvh.forward_kinematics());
}

}  // namespace effort
