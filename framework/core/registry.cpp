#include "framework/core/registry.h"

#include <algorithm>

#include "framework/core/strings.h"

namespace effort {

std::vector<std::string> RegistryBase::names() const {
  std::vector<std::string> out;
  for (const auto* p : list()) out.push_back(p->name);
  return out;
}

const PluginInfo& RegistryBase::get(const std::string& name, const std::string& where) const {
  if (const PluginInfo* p = find(name)) return *p;
  throw Error(ErrorCode::kConfig, where,
              "unknown " + kind() + " plugin '" + name + "'" + did_you_mean(name, names()) +
                  " (known: " + join(names(), ", ") + ")");
}

namespace registries {
namespace {
std::vector<RegistryBase*>& table() {
  static std::vector<RegistryBase*> t;
  return t;
}
}  // namespace

void add(RegistryBase* r) { table().push_back(r); }

RegistryBase* find(const std::string& kind) {
  for (auto* r : table())
    if (r->kind() == kind) return r;
  return nullptr;
}

std::vector<RegistryBase*> all() {
  auto t = table();
  std::sort(t.begin(), t.end(), [](RegistryBase* a, RegistryBase* b) { return a->kind() < b->kind(); });
  return t;
}
}  // namespace registries

}  // namespace effort
