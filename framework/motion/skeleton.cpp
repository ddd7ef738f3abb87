#include "framework/motion/skeleton.h"

#include <algorithm>

#include <yaml-cpp/yaml.h>

#include <memory>
#include <mutex>
#include <set>

#include "framework/core/error.h"
#include "framework/core/resources.h"
#include "framework/core/strings.h"
#include "framework/motion/npy.h"

namespace effort {

std::vector<int> Grouping::joints_only_in(const std::vector<bool>& marked) const {
  std::vector<int> out;
  for (size_t k = 0; k < groups.size(); ++k) {
    if (k >= marked.size() || !marked[k]) continue;
    for (int j : groups[k]) {
      bool shared = false;
      for (size_t o = 0; o < groups.size() && !shared; ++o)
        shared =
            !(o < marked.size() && marked[o]) && std::find(groups[o].begin(), groups[o].end(), j) != groups[o].end();
      if (!shared && std::find(out.begin(), out.end(), j) == out.end()) out.push_back(j);
    }
  }
  return out;
}

std::vector<bool> Grouping::riding_on(int carrier, const std::vector<int>& parents) const {
  std::vector<bool> out(groups.size(), false);
  if (carrier < 0 || carrier >= static_cast<int>(groups.size())) return out;
  const std::vector<int>& c = groups[static_cast<size_t>(carrier)];
  const int n = static_cast<int>(parents.size());
  auto parent = [&](int j) { return j >= 0 && j < n ? parents[static_cast<size_t>(j)] : -1; };
  auto below_carrier = [&](int j) {
    // At most n steps up: a malformed table with a cycle ends rather than loops.
    int a = parent(j);
    for (int steps = 0; a >= 0 && steps < n; ++steps, a = parent(a))
      if (std::find(c.begin(), c.end(), a) != c.end()) return true;
    return false;
  };
  for (size_t k = 0; k < groups.size(); ++k)
    if (static_cast<int>(k) != carrier)
      for (int j : groups[k]) out[k] = out[k] || below_carrier(j);
  return out;
}

int Grouping::index(const std::string& g) const {
  for (size_t i = 0; i < group_names.size(); ++i)
    if (group_names[i] == g) return static_cast<int>(i);
  throw Error("unknown region '" + g + "' in grouping '" + name + "'" + did_you_mean(g, group_names) +
              " (known: " + join(group_names, ", ") + ")");
}

std::vector<int> SkeletonDef::feet() const {
  std::vector<int> out = feet_left;
  out.insert(out.end(), feet_right.begin(), feet_right.end());
  return out;
}

std::vector<bool> SkeletonDef::ground_carriers() const {
  const Grouping& g = effort_regions();
  const std::vector<int> all = feet();
  std::vector<bool> out(g.groups.size(), false);
  for (size_t k = 0; k < g.groups.size(); ++k)
    for (int j : g.groups[k]) out[k] = out[k] || std::find(all.begin(), all.end(), j) != all.end();
  return out;
}

int SkeletonDef::index(const std::string& joint) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i] == joint) return static_cast<int>(i);
  throw Error("unknown joint '" + joint + "' in skeleton '" + name + "'" + did_you_mean(joint, joints));
}

std::vector<std::string> SkeletonDef::grouping_names() const {
  std::vector<std::string> out;
  for (const auto& kv : groupings) out.push_back(kv.first);
  return out;
}

const Grouping& SkeletonDef::grouping(const std::string& g) const {
  auto it = groupings.find(g);
  if (it == groupings.end())
    throw Error("unknown grouping '" + g + "' for skeleton '" + name + "'" + did_you_mean(g, grouping_names()) +
                " (known: " + join(grouping_names(), ", ") + ")");
  return it->second;
}

const Grouping& SkeletonDef::effort_regions() const {
  if (effort_grouping.empty())
    throw Error(
        ErrorCode::kConfig, "skeleton '" + name + "'",
        "names no effort_grouping (one of: " + join(grouping_names(), ", ") + ") and has more than one grouping");
  return grouping(effort_grouping);
}

std::vector<Vec3> SkeletonDef::reference_offsets() const {
  std::vector<Vec3> out(joints.size());
  for (size_t i = 0; i < joints.size(); ++i) out[i] = raw_offsets[i] * reference_lengths[i];
  return out;
}

namespace {

std::string at_mark(const std::string& src, const YAML::Node& n) {
  return src + ":" + std::to_string(n.Mark().line + 1) + ":" + std::to_string(n.Mark().column + 1);
}

template <class T>
T read(const YAML::Node& root, const std::string& key, const std::string& src) {
  YAML::Node n = root[key];
  if (!n) throw Error(ErrorCode::kInvalidArgument, src, "skeleton definition has no '" + key + "'");
  try {
    return n.as<T>();
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, at_mark(src, n), "skeleton field '" + key + "' has the wrong type");
  }
}

}  // namespace

SkeletonDef SkeletonDef::parse(const std::string& text, const std::string& src) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw Error(ErrorCode::kInvalidArgument, src + ":" + std::to_string(e.mark.line + 1), "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw Error(ErrorCode::kInvalidArgument, src, "a skeleton definition must be a mapping");
  SkeletonDef s;
  s.name = read<std::string>(root, "name", src);
  s.title = root["title"] ? root["title"].as<std::string>() : s.name;
  s.joints = read<std::vector<std::string>>(root, "joints", src);
  s.parents = read<std::vector<int>>(root, "parents", src);
  s.chains = read<std::vector<std::vector<int>>>(root, "kinematic_chain", src);
  auto raw = read<std::vector<std::vector<double>>>(root, "raw_offsets", src);
  s.reference_lengths = read<std::vector<double>>(root, "reference_bone_lengths", src);
  auto face = read<std::vector<int>>(root, "face_joints", src);
  auto legs = read<std::vector<int>>(root, "leg_joints", src);
  YAML::Node feet = root["feet"];
  if (!feet || !feet["left"] || !feet["right"])
    throw Error(ErrorCode::kInvalidArgument, src, "skeleton needs feet: {left: [...], right: [...]}");
  s.feet_left = feet["left"].as<std::vector<int>>();
  s.feet_right = feet["right"].as<std::vector<int>>();

  const size_t n = s.joints.size();
  auto bad = [&](const std::string& m) { throw Error(ErrorCode::kInvalidArgument, src, m); };
  if (n < 2) bad("a skeleton needs at least 2 joints");
  if (s.parents.size() != n)
    bad("parents has " + std::to_string(s.parents.size()) + " entries for " + std::to_string(n) + " joints");
  if (raw.size() != n)
    bad("raw_offsets has " + std::to_string(raw.size()) + " entries for " + std::to_string(n) + " joints");
  if (s.reference_lengths.size() != n)
    bad("reference_bone_lengths has " + std::to_string(s.reference_lengths.size()) + " entries for " +
        std::to_string(n) + " joints");
  if (face.size() != 4) bad("face_joints needs 4 joints: r_hip, l_hip, r_shoulder, l_shoulder");
  if (legs.size() != 2) bad("leg_joints needs 2 joints");
  auto check_index = [&](int j, const std::string& what) {
    if (j < 0 || static_cast<size_t>(j) >= n)
      bad(what + ": joint index " + std::to_string(j) + " out of range [0, " + std::to_string(n - 1) + "]");
  };
  for (size_t i = 0; i < n; ++i) {
    if (i == 0 && s.parents[0] != -1) bad("joint 0 must be the root (parent -1)");
    if (i > 0 && (s.parents[i] < 0 || static_cast<size_t>(s.parents[i]) >= i))
      bad("parent of joint " + std::to_string(i) + " must be an earlier joint");
    if (raw[i].size() != 3) bad("raw_offsets[" + std::to_string(i) + "] must have 3 numbers");
    s.raw_offsets.push_back({raw[i][0], raw[i][1], raw[i][2]});
  }
  for (int k = 0; k < 4; ++k) {
    check_index(face[k], "face_joints");
    s.face[k] = face[k];
  }
  for (int k = 0; k < 2; ++k) {
    check_index(legs[k], "leg_joints");
    s.leg_joints[k] = legs[k];
  }
  for (int j : s.feet_left) check_index(j, "feet.left");
  for (int j : s.feet_right) check_index(j, "feet.right");
  for (const auto& c : s.chains) {
    if (c.size() < 2) bad("each kinematic chain needs at least 2 joints");
    for (size_t k = 0; k < c.size(); ++k) {
      check_index(c[k], "kinematic_chain");
      if (k > 0 && s.parents[c[k]] != c[k - 1])
        bad("kinematic_chain: joint " + std::to_string(c[k]) + " does not follow its parent");
    }
  }
  if (YAML::Node gs = root["groupings"]) {
    for (auto it = gs.begin(); it != gs.end(); ++it) {
      Grouping g;
      g.name = it->first.as<std::string>();
      g.doc = it->second["doc"] ? it->second["doc"].as<std::string>() : "";
      YAML::Node groups = it->second["groups"];
      if (!groups || !groups.IsMap()) bad("grouping '" + g.name + "' needs groups: {name: [joints]}");
      for (auto gi = groups.begin(); gi != groups.end(); ++gi) {
        g.group_names.push_back(gi->first.as<std::string>());
        auto js = gi->second.as<std::vector<int>>();
        if (js.empty()) bad("grouping '" + g.name + "', group '" + g.group_names.back() + "' is empty");
        for (int j : js) check_index(j, "grouping " + g.name);
        g.groups.push_back(js);
      }
      s.groupings[g.name] = g;
    }
  }
  if (YAML::Node eg = root["effort_grouping"]) {
    s.effort_grouping = eg.as<std::string>();
    if (!s.groupings.count(s.effort_grouping))
      bad("effort_grouping '" + s.effort_grouping + "' is not one of its groupings (" + join(s.grouping_names(), ", ") +
          ")");
  } else if (s.groupings.size() == 1) {
    s.effort_grouping = s.groupings.begin()->first;
  }
  if (YAML::Node vp = root["vae_pooling"]) {
    s.pool_level1 = vp["level1"].as<std::vector<std::vector<int>>>();
    s.pool_level2 = vp["level2"].as<std::vector<std::vector<int>>>();
    std::vector<int> covered(n, 0);
    for (const auto& node : s.pool_level1) {
      if (node.empty()) bad("vae_pooling.level1 has an empty node");
      for (int j : node) {
        check_index(j, "vae_pooling.level1");
        covered[j] = 1;
      }
    }
    for (size_t j = 0; j < n; ++j)
      if (!covered[j]) bad("vae_pooling.level1 leaves joint " + std::to_string(j) + " out");
    for (const auto& grp : s.pool_level2) {
      if (grp.empty()) bad("vae_pooling.level2 has an empty group");
      for (int k : grp)
        if (k < 0 || static_cast<size_t>(k) >= s.pool_level1.size())
          bad("vae_pooling.level2: node " + std::to_string(k) + " out of range");
    }
  }
  return s;
}

SkeletonDef SkeletonDef::load_file(const std::string& path) { return parse(read_file(path), path); }

const SkeletonDef& SkeletonDef::builtin(const std::string& name) {
  static std::mutex m;
  static std::map<std::string, std::unique_ptr<SkeletonDef>> cache;
  std::lock_guard<std::mutex> lock(m);
  auto it = cache.find(name);
  if (it != cache.end()) return *it->second;
  std::string res = "framework/motion/skeletons/" + name + ".yaml";
  SkeletonDef s = resources::has(res) ? parse(resources::get(res), res) : load_file(name);
  auto& slot = cache[name];
  slot = std::make_unique<SkeletonDef>(std::move(s));
  return *slot;
}

}  // namespace effort
