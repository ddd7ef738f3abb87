#pragma once
// Declarative schemas for config sections and plugins: each field has a type, a default, a range
// or a set of choices, and a one-line doc. Validation reports every problem at once.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "framework/core/registration.h"

namespace effort {

class Config;
class Schema;

enum class FieldType { kInt, kFloat, kBool, kString, kList, kMap, kPlugin, kAny };
std::string to_string(FieldType t);

/// One key of a schema.
struct Field {
  std::string name;
  FieldType type = FieldType::kAny;
  std::string doc;
  YAML::Node default_value{YAML::NodeType::Undefined};  // undefined: no default
  bool required = false;
  std::optional<double> min, max;       // numbers; list lengths use min_items/max_items
  std::vector<std::string> choices;     // strings, or the elements of a list of strings
  FieldType element = FieldType::kAny;  // list element type
  std::optional<size_t> min_items, max_items;
  std::shared_ptr<Schema> sub;  // kMap: nested schema (null: any mapping)
  std::string plugin_kind;      // kPlugin, or a list of kPlugin elements
};

/// An ordered set of fields, built with chained calls.
class Schema {
 public:
  Schema& add(Field f);
  Schema& integer(const std::string& name, long def, long min, long max, const std::string& doc);
  Schema& number(const std::string& name, double def, double min, double max, const std::string& doc);
  Schema& boolean(const std::string& name, bool def, const std::string& doc);
  Schema& string(const std::string& name, const std::string& def, const std::string& doc,
                 std::vector<std::string> choices = {});
  /// A string with no default that must be given.
  Schema& required_string(const std::string& name, const std::string& doc);
  Schema& string_list(const std::string& name, std::vector<std::string> def, const std::string& doc,
                      std::vector<std::string> choices = {}, size_t min_items = 0);
  Schema& number_list(const std::string& name, std::vector<double> def, const std::string& doc);
  Schema& map(const std::string& name, Schema sub, const std::string& doc);
  /// A nested plugin: a mapping with `type:` naming an entry of the registry of `kind`.
  Schema& plugin(const std::string& name, const std::string& kind, const std::string& default_type,
                 const std::string& doc);
  /// A list whose elements are plugins of `kind`.
  Schema& plugin_list(const std::string& name, const std::string& kind, const std::string& doc);
  /// Accept keys that are not declared (for free-form sections).
  Schema& open(bool allow = true);

  const std::vector<Field>& fields() const { return fields_; }
  const Field* find(const std::string& name) const;
  bool is_open() const { return open_; }
  std::vector<std::string> names() const;

 private:
  std::vector<Field> fields_;
  bool open_ = false;
};

/// One validation problem, with the source of the offending value.
struct ConfigIssue {
  std::string where;  // file:line:col or "command line"
  std::string path;   // dotted path
  std::string message;
  std::string str() const;
};

/// Validates the subtree of `config` at `path` against `schema`, writing defaults into the config
/// (source "default") and appending every problem to `issues`.
void validate(Config& config, const std::string& path, const Schema& schema, std::vector<ConfigIssue>& issues);
/// Throws one effort::Error (kConfig) listing every issue, or returns if there are none.
void throw_if_issues(const std::vector<ConfigIssue>& issues, const std::string& what);

/// A field holding one plugin of `kind` (a mapping with `type:`), defaulting to `default_type`.
Field plugin_field(const std::string& name, const std::string& kind, const std::string& default_type,
                   const std::string& doc);

/// The top-level schema of an experiment file; framework modules add their sections to it.
Schema& experiment_schema();
/// Adds a section (EFFORT_EXPERIMENT_SECTION); a name added twice is duplicate_registration's error.
bool add_experiment_section(Field field, const char* file = "", int line = 0);
/// Validates a whole experiment config (all errors at once); throws on any.
void validate_experiment(Config& config);

}  // namespace effort

/// Adds a top-level section to the experiment schema, in one line next to the code that reads it.
#define EFFORT_EXPERIMENT_SECTION(FIELD_EXPR) \
  EFFORT_AT_LOAD(::effort::add_experiment_section(FIELD_EXPR, __FILE__, __LINE__))
