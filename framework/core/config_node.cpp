#include "framework/core/config_node.h"

#include <memory>

#include "framework/core/config.h"
#include "framework/core/error.h"

namespace effort {

ConfigNode::ConfigNode(const Config& config, std::string path) : config_(&config), path_(std::move(path)) {}

ConfigNode ConfigNode::standalone(const std::string& yaml_text) {
  auto owned = std::make_shared<Config>(Config::parse(yaml_text, "<inline>"));
  ConfigNode n(*owned, "");
  n.owned_ = owned;
  return n;
}

ConfigNode ConfigNode::child(const std::string& key) const {
  ConfigNode n(*config_, join_path(path_, key));
  n.owned_ = owned_;
  return n;
}

bool ConfigNode::has(const std::string& key) const {
  YAML::Node n = node(key);
  return n.IsDefined() && !n.IsNull();
}

YAML::Node ConfigNode::node(const std::string& key) const {
  return config_->at(key.empty() ? path_ : join_path(path_, key));
}

std::string ConfigNode::where(const std::string& key) const {
  std::string p = key.empty() ? path_ : join_path(path_, key);
  return config_->where(p) + ": " + (p.empty() ? "<root>" : p);
}

template <class T>
T ConfigNode::get(const std::string& key, const char* type_name) const {
  YAML::Node n = node(key);
  if (!n.IsDefined() || n.IsNull()) throw Error(ErrorCode::kConfig, where(key), "missing required value");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw Error(ErrorCode::kConfig, where(key), std::string("expected ") + type_name);
  }
}

std::string ConfigNode::get_string(const std::string& key) const { return get<std::string>(key, "a string"); }
long ConfigNode::get_int(const std::string& key) const { return get<long>(key, "an integer"); }
double ConfigNode::get_double(const std::string& key) const { return get<double>(key, "a number"); }
bool ConfigNode::get_bool(const std::string& key) const { return get<bool>(key, "true or false"); }
std::vector<std::string> ConfigNode::get_strings(const std::string& key) const {
  return get<std::vector<std::string>>(key, "a list of strings");
}
std::vector<double> ConfigNode::get_doubles(const std::string& key) const {
  return get<std::vector<double>>(key, "a list of numbers");
}

}  // namespace effort
