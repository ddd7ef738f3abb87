#pragma once
// The one config reader: YAML files with `base:` includes, command-line overrides `a.b=v`, and a
// record of where every value came from (file:line:col, "command line" or "default").
#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace effort {

/// Where a config value came from.
struct Source {
  std::string file;  // a path, "command line" or "default"
  int line = 0, col = 0;
  std::string str() const;
};

/// A fully merged configuration tree plus the source of each node, by dotted path.
class Config {
 public:
  Config();
  // Copies are deep: yaml-cpp nodes share their tree, and a sweep run must never edit its base.
  Config(const Config& other);
  Config& operator=(const Config& other);
  Config(Config&&) = default;
  Config& operator=(Config&&) = default;
  /// Loads `path`, resolving `base:` (a path or a list, relative to the including file) first.
  static Config load(const std::string& path);
  static Config parse(const std::string& yaml_text, const std::string& name = "<string>");

  /// Applies "a.b.c=value"; the value is parsed as YAML ("[1, 2]", "true", "0.5", "text").
  void apply_override(const std::string& assignment, const Source& source = {"command line"});
  /// Sets (creating maps on the way) the value at a dotted path.
  void set(const std::string& dotted, const YAML::Node& value, const Source& source);
  void erase(const std::string& dotted);
  /// Merges a YAML tree on top of this one (maps merge key by key, everything else replaces).
  void merge(const YAML::Node& tree, const std::string& file, const std::string& prefix = "");
  /// Merges another config on top of this one, keeping the other's sources.
  void merge(const Config& other);

  YAML::Node root() const { return root_; }
  /// The node at a dotted path, or an undefined node.
  YAML::Node at(const std::string& dotted) const;
  bool has(const std::string& dotted) const;
  /// The source of the node at `dotted`, or of its nearest ancestor that has one.
  Source source(const std::string& dotted) const;
  /// "file:line:col: path: message" (location left out when unknown).
  std::string where(const std::string& dotted) const;
  /// The source of the key (not the value) at `dotted`, for "unknown key" messages.
  Source key_source(const std::string& dotted) const;
  const std::string& file() const { return file_; }

  /// The resolved YAML, each value followed by "# source" when `with_sources`.
  std::string dump(bool with_sources = true) const;

 private:
  using SourceOf = std::function<Source(const std::string& path, const YAML::Node& node)>;
  void merge_at(const std::string& path, const YAML::Node& node, const SourceOf& source_of);
  void record_sources(const std::string& path, const YAML::Node& node, const SourceOf& source_of);
  void forget_sources(const std::string& path);

  YAML::Node root_;
  std::map<std::string, Source> sources_;
  std::string file_;
};

/// Splits "a.b.c" into its keys.
std::vector<std::string> split_path(const std::string& dotted);
std::string join_path(const std::string& prefix, const std::string& key);

}  // namespace effort
