#pragma once
// A view of one validated subtree of a Config, handed to plugin constructors. Getters name the
// full dotted path and source of a value when it is missing or has the wrong type.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <vector>

namespace effort {

class Config;

/// One subtree (a section or a plugin's settings) of a Config.
class ConfigNode {
 public:
  ConfigNode(const Config& config, std::string path);
  /// A node over a standalone YAML tree (for plugins built outside an experiment file).
  static ConfigNode standalone(const std::string& yaml_text);

  ConfigNode child(const std::string& key) const;
  bool has(const std::string& key) const;
  YAML::Node node(const std::string& key = "") const;

  std::string get_string(const std::string& key) const;
  long get_int(const std::string& key) const;
  double get_double(const std::string& key) const;
  bool get_bool(const std::string& key) const;
  std::vector<std::string> get_strings(const std::string& key) const;
  std::vector<double> get_doubles(const std::string& key) const;

  const std::string& path() const { return path_; }
  std::string where(const std::string& key = "") const;
  const Config& config() const { return *config_; }

 private:
  template <class T>
  T get(const std::string& key, const char* type_name) const;
  std::shared_ptr<Config> owned_;
  const Config* config_;
  std::string path_;
};

}  // namespace effort
