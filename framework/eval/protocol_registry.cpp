#include "framework/eval/protocol_registry.h"

#include <map>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {
namespace {

std::map<std::string, ProtocolInfo>& table() {
  static auto* t = new std::map<std::string, ProtocolInfo>();  // never destroyed: registrations outlive static teardown
  return *t;
}

}  // namespace

namespace protocols {

bool add(ProtocolInfo info, const char* file, int line) {
  auto& t = table();
  if (auto it = t.find(info.name); it != t.end())
    throw Error(ErrorCode::kInternal, "", "duplicate evaluation protocol '" + info.name + "': registered at " + it->second.file + ":" +
                                              std::to_string(it->second.line) + " and at " + file + ":" + std::to_string(line));
  info.file = file;
  info.line = line;
  const std::string name = info.name;
  t.emplace(name, std::move(info));
  return true;
}

std::vector<const ProtocolInfo*> all() {
  std::vector<const ProtocolInfo*> out;
  for (const auto& [name, info] : table()) out.push_back(&info);
  return out;
}

const ProtocolInfo* find(const std::string& name) {
  auto it = table().find(name);
  return it == table().end() ? nullptr : &it->second;
}

const ProtocolInfo& get(const std::string& name, const std::string& where) {
  if (const ProtocolInfo* p = find(name)) return *p;
  std::vector<std::string> known;
  for (const auto& [n, info] : table()) known.push_back(n);
  throw Error(ErrorCode::kInvalidArgument, where, "'" + name + "' is not an evaluation protocol" + did_you_mean(name, known) + " (protocols: " + join(known, ", ") + ")");
}

}  // namespace protocols

std::string report_number(const YAML::Node& root, std::initializer_list<const char*> path, int digits) {
  // Looked up through const nodes: a non-const operator[] would add the key to the tree, and
  // assignment would overwrite the node's content (yaml-cpp nodes are references).
  YAML::Node n;
  n.reset(root);
  for (const char* key : path) {
    const YAML::Node& cur = n;
    if (!cur.IsMap() || !cur[key]) return "-";
    n.reset(cur[key]);
  }
  if (!n.IsScalar()) return "-";
  try {
    return fixed(n.as<double>(), digits);
  } catch (const YAML::Exception&) {
    return "-";
  }
}

}  // namespace effort
