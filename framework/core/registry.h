#pragma once
// Typed plugin registries. A plugin registers itself with one line next to its definition:
//   EFFORT_REGISTER(Dataset, "humanml3d", HumanML3DDataset, "HumanML3D layout reader");
// where the class has `static Schema schema()` and a constructor taking `const ConfigNode&`.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "framework/core/config_node.h"
#include "framework/core/error.h"
#include "framework/core/registration.h"
#include "framework/core/schema.h"

namespace effort {

/// What `effort plugins` shows of one registered plugin.
struct PluginInfo {
  std::string kind, name, doc, file;
  int line = 0;
  Schema schema;
  std::string library;  // the plugin library it came from; "" for the program's own
};

/// The kind-independent face of a registry, for listing and for config validation.
class RegistryBase {
 public:
  virtual ~RegistryBase() = default;
  virtual const std::string& kind() const = 0;
  virtual std::vector<const PluginInfo*> list() const = 0;
  virtual const PluginInfo* find(const std::string& name) const = 0;
  /// Throws kConfig naming the kind, the name, `where`, the known names and the nearest one.
  const PluginInfo& get(const std::string& name, const std::string& where) const;
  std::vector<std::string> names() const;
};

namespace registries {
void add(RegistryBase* registry);
RegistryBase* find(const std::string& kind);
std::vector<RegistryBase*> all();
}  // namespace registries

/// The registry of one plugin kind; `Base::kKind` names the kind ("dataset", "denoiser", ...).
template <class Base>
class Registry : public RegistryBase {
 public:
  using Factory = std::function<std::unique_ptr<Base>(const ConfigNode&)>;

  static Registry& instance() {
    static Registry* r = new Registry();  // never destroyed: plugins may outlive static teardown
    return *r;
  }

  bool add(const std::string& name, const std::string& doc, Schema schema, Factory factory, const char* file,
           int line) {
    auto it = entries_.find(name);
    if (it != entries_.end())
      duplicate_registration(kind_ + " plugin", name, registered_at(it->second.info.file, it->second.info.line),
                             registered_at(file, line));
    entries_[name] =
        Entry{PluginInfo{kind_, name, doc, file, line, std::move(schema), registering_library()}, std::move(factory)};
    return true;
  }

  /// Builds the plugin named by `node["type"]` (validated beforehand by the experiment schema).
  std::unique_ptr<Base> create(const ConfigNode& node) const {
    std::string type = node.get_string("type");
    get(type, node.where("type"));
    return entries_.at(type).factory(node);
  }
  std::unique_ptr<Base> create(const std::string& type, const ConfigNode& node) const {
    get(type, node.where());
    return entries_.at(type).factory(node);
  }

  const std::string& kind() const override { return kind_; }
  std::vector<const PluginInfo*> list() const override {
    std::vector<const PluginInfo*> out;
    for (const auto& kv : entries_) out.push_back(&kv.second.info);
    return out;
  }
  const PluginInfo* find(const std::string& name) const override {
    auto it = entries_.find(name);
    return it == entries_.end() ? nullptr : &it->second.info;
  }

 private:
  struct Entry {
    PluginInfo info;
    Factory factory;
  };
  Registry() : kind_(Base::kKind) { registries::add(this); }
  std::string kind_;
  std::map<std::string, Entry> entries_;
};

}  // namespace effort

/// Registers CLASS under NAME in the registry of BASE; one line next to the class definition.
#define EFFORT_REGISTER(BASE, NAME, CLASS, DOC)                                                                    \
  EFFORT_AT_LOAD(::effort::Registry<BASE>::instance().add(                                                         \
      NAME, DOC, CLASS::schema(),                                                                                  \
      [](const ::effort::ConfigNode& n) -> std::unique_ptr<BASE> { return std::make_unique<CLASS>(n); }, __FILE__, \
      __LINE__))
