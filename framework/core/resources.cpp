#include "framework/core/resources.h"

#include <map>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort::resources {
namespace {
std::map<std::string, std::string>& table() {
  static std::map<std::string, std::string> t;
  return t;
}
}  // namespace

bool add(const std::string& name, const char* content) {
  table()[name] = content;
  return true;
}

bool has(const std::string& name) { return table().count(name) > 0; }

const std::string& get(const std::string& name) {
  auto it = table().find(name);
  if (it == table().end())
    throw Error(ErrorCode::kNotFound, name, "no such built-in resource" + did_you_mean(name, names()));
  return it->second;
}

std::vector<std::string> names() {
  std::vector<std::string> out;
  for (const auto& kv : table()) out.push_back(kv.first);
  return out;
}

}  // namespace effort::resources
