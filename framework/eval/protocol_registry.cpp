#include "framework/eval/protocol_registry.h"

#include <map>

#include "framework/core/error.h"
#include "framework/core/json.h"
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
    duplicate_registration("evaluation protocol", info.name, registered_at(it->second.file, it->second.line),
                           registered_at(file, line));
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
  throw Error(ErrorCode::kInvalidArgument, where,
              "'" + name + "' is not an evaluation protocol" + did_you_mean(name, known) +
                  " (protocols: " + join(known, ", ") + ")");
}

}  // namespace protocols

std::string report_number(const Json& root, std::initializer_list<const char*> path, int digits) {
  const Json* n = &root;
  for (const char* key : path) {
    if (!n->is_object()) return "-";
    auto it = n->find(key);
    if (it == n->end()) return "-";
    n = &*it;
  }
  return n->is_number() ? fixed(n->get<double>(), digits) : "-";
}

}  // namespace effort
