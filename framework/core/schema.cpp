#include "framework/core/schema.h"

#include <cmath>
#include <map>
#include <sstream>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/registration.h"
#include "framework/core/registry.h"
#include "framework/core/strings.h"

namespace effort {

std::string to_string(FieldType t) {
  switch (t) {
    case FieldType::kInt:
      return "integer";
    case FieldType::kFloat:
      return "number";
    case FieldType::kBool:
      return "boolean";
    case FieldType::kString:
      return "string";
    case FieldType::kList:
      return "list";
    case FieldType::kMap:
      return "mapping";
    case FieldType::kPlugin:
      return "plugin";
    case FieldType::kAny:
      return "any";
  }
  return "?";
}

Schema& Schema::add(Field f) {
  for (auto& existing : fields_)
    if (existing.name == f.name) {
      existing = std::move(f);
      return *this;
    }
  fields_.push_back(std::move(f));
  return *this;
}

Schema& Schema::integer(const std::string& name, long def, long min, long max, const std::string& doc) {
  Field f{name, FieldType::kInt, doc};
  f.default_value = YAML::Node(def);
  f.min = static_cast<double>(min);
  f.max = static_cast<double>(max);
  return add(std::move(f));
}

Schema& Schema::number(const std::string& name, double def, double min, double max, const std::string& doc) {
  Field f{name, FieldType::kFloat, doc};
  f.default_value = YAML::Node(def);
  f.min = min;
  f.max = max;
  return add(std::move(f));
}

Schema& Schema::boolean(const std::string& name, bool def, const std::string& doc) {
  Field f{name, FieldType::kBool, doc};
  f.default_value = YAML::Node(def);
  return add(std::move(f));
}

Schema& Schema::string(const std::string& name, const std::string& def, const std::string& doc,
                       std::vector<std::string> choices) {
  Field f{name, FieldType::kString, doc};
  f.default_value = YAML::Node(def);
  f.choices = std::move(choices);
  return add(std::move(f));
}

Schema& Schema::required_string(const std::string& name, const std::string& doc) {
  Field f{name, FieldType::kString, doc};
  f.required = true;
  return add(std::move(f));
}

Schema& Schema::string_list(const std::string& name, std::vector<std::string> def, const std::string& doc,
                            std::vector<std::string> choices, size_t min_items) {
  Field f{name, FieldType::kList, doc};
  f.element = FieldType::kString;
  f.default_value = YAML::Node(def);
  f.choices = std::move(choices);
  if (min_items) f.min_items = min_items;
  return add(std::move(f));
}

Schema& Schema::number_list(const std::string& name, std::vector<double> def, const std::string& doc) {
  Field f{name, FieldType::kList, doc};
  f.element = FieldType::kFloat;
  f.default_value = YAML::Node(def);
  return add(std::move(f));
}

Schema& Schema::map(const std::string& name, Schema sub, const std::string& doc) {
  Field f{name, FieldType::kMap, doc};
  f.sub = std::make_shared<Schema>(std::move(sub));
  return add(std::move(f));
}

Field plugin_field(const std::string& name, const std::string& kind, const std::string& default_type,
                   const std::string& doc) {
  Field f{name, FieldType::kPlugin, doc};
  f.plugin_kind = kind;
  if (!default_type.empty()) f.default_value = YAML::Node(default_type);
  return f;
}

Schema& Schema::plugin(const std::string& name, const std::string& kind, const std::string& default_type,
                       const std::string& doc) {
  return add(plugin_field(name, kind, default_type, doc));
}

Schema& Schema::plugin_list(const std::string& name, const std::string& kind, const std::string& doc) {
  Field f{name, FieldType::kList, doc};
  f.element = FieldType::kPlugin;
  f.plugin_kind = kind;
  return add(std::move(f));
}

Schema& Schema::open(bool allow) {
  open_ = allow;
  return *this;
}

const Field* Schema::find(const std::string& name) const {
  for (const auto& f : fields_)
    if (f.name == name) return &f;
  return nullptr;
}

std::vector<std::string> Schema::names() const {
  std::vector<std::string> out;
  for (const auto& f : fields_) out.push_back(f.name);
  return out;
}

std::string ConfigIssue::str() const {
  std::string s = where.empty() ? "" : where + ": ";
  return s + (path.empty() ? "" : path + ": ") + message;
}

namespace {

std::string num_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

bool scalar_is(const YAML::Node& n, FieldType t) {
  if (!n.IsScalar()) return false;
  try {
    switch (t) {
      case FieldType::kInt: {
        n.as<long>();
        return true;
      }
      case FieldType::kFloat: {
        double v = n.as<double>();
        return std::isfinite(v);
      }
      case FieldType::kBool: {
        n.as<bool>();
        return true;
      }
      case FieldType::kString:
        return true;
      default:
        return true;
    }
  } catch (const YAML::Exception&) {
    return false;
  }
}

std::string range_text(const Field& f) {
  if (f.min && f.max) return " in [" + num_text(*f.min) + ", " + num_text(*f.max) + "]";
  if (f.min) return " >= " + num_text(*f.min);
  if (f.max) return " <= " + num_text(*f.max);
  return "";
}

void check_scalar(const Config& cfg, const std::string& path, const YAML::Node& n, const Field& f, FieldType t,
                  std::vector<ConfigIssue>& issues) {
  auto issue = [&](const std::string& msg) { issues.push_back({cfg.where(path), path, msg}); };
  if (!scalar_is(n, t)) {
    std::string got = n.IsScalar() ? "'" + n.Scalar() + "'"
                                   : (n.IsMap()        ? "a mapping"
                                      : n.IsSequence() ? "a list"
                                                       : "null");
    issue("expected " + to_string(t) + range_text(f) + ", got " + got);
    return;
  }
  if (t == FieldType::kInt || t == FieldType::kFloat) {
    double v = n.as<double>();
    if ((f.min && v < *f.min) || (f.max && v > *f.max))
      issue("value " + n.Scalar() + " out of range: expected " + to_string(t) + range_text(f));
  }
  if (t == FieldType::kString && !f.choices.empty()) {
    std::string v = n.Scalar();
    bool ok = false;
    for (const auto& c : f.choices) ok = ok || c == v;
    if (!ok) issue("'" + v + "' is not one of: " + join(f.choices, ", ") + did_you_mean(v, f.choices));
  }
}

void validate_plugin(Config& cfg, const std::string& path, const std::string& kind, std::vector<ConfigIssue>& issues) {
  YAML::Node n = cfg.at(path);
  if (!n.IsMap()) {
    issues.push_back({cfg.where(path), path, "expected a mapping with 'type:' naming a " + kind + " plugin"});
    return;
  }
  RegistryBase* reg = registries::find(kind);
  if (!reg) {
    issues.push_back({cfg.where(path), path, "no plugin of kind '" + kind + "' is built into this binary"});
    return;
  }
  YAML::Node type = n["type"];
  if (!type || !type.IsScalar()) {
    issues.push_back({cfg.where(path), path + ".type",
                      "missing 'type:' (known " + kind + " plugins: " + join(reg->names(), ", ") + ")"});
    return;
  }
  const PluginInfo* info = reg->find(type.Scalar());
  if (!info) {
    issues.push_back({cfg.where(path + ".type"), path + ".type",
                      "unknown " + kind + " plugin '" + type.Scalar() + "'" +
                          did_you_mean(type.Scalar(), reg->names()) + " (known: " + join(reg->names(), ", ") + ")"});
    return;
  }
  Schema s = info->schema;
  Field t{"type", FieldType::kString, "plugin name"};
  s.add(t);
  validate(cfg, path, s, issues);
}

void validate_field(Config& cfg, const std::string& path, const Field& f, std::vector<ConfigIssue>& issues) {
  YAML::Node n = cfg.at(path);
  if (!n.IsDefined() || n.IsNull()) {
    if (f.default_value.IsDefined()) {
      if (f.type == FieldType::kPlugin) {
        YAML::Node m(YAML::NodeType::Map);
        m["type"] = f.default_value;
        cfg.set(path, m, Source{"default"});
      } else {
        cfg.set(path, YAML::Clone(f.default_value), Source{"default"});
      }
      n.reset(cfg.at(path));
      if (f.type != FieldType::kPlugin) return;
    } else if (f.type == FieldType::kMap && f.sub) {
      cfg.set(path, YAML::Node(YAML::NodeType::Map), Source{"default"});
      n.reset(cfg.at(path));
    } else {
      if (f.required)
        issues.push_back({cfg.where(path), path, "missing required " + to_string(f.type) + " (" + f.doc + ")"});
      return;
    }
  }
  switch (f.type) {
    case FieldType::kInt:
    case FieldType::kFloat:
    case FieldType::kBool:
    case FieldType::kString:
      check_scalar(cfg, path, n, f, f.type, issues);
      break;
    case FieldType::kList: {
      if (!n.IsSequence()) {
        issues.push_back({cfg.where(path), path, "expected a list of " + to_string(f.element)});
        break;
      }
      if (f.min_items && n.size() < *f.min_items)
        issues.push_back({cfg.where(path), path, "expected at least " + std::to_string(*f.min_items) + " items"});
      if (f.max_items && n.size() > *f.max_items)
        issues.push_back({cfg.where(path), path, "expected at most " + std::to_string(*f.max_items) + " items"});
      for (size_t i = 0; i < n.size(); ++i) {
        std::string p = join_path(path, std::to_string(i));
        if (f.element == FieldType::kPlugin)
          validate_plugin(cfg, p, f.plugin_kind, issues);
        else if (f.element != FieldType::kAny)
          check_scalar(cfg, p, n[i], f, f.element, issues);
      }
      break;
    }
    case FieldType::kMap:
      if (!n.IsMap())
        issues.push_back({cfg.where(path), path, "expected a mapping"});
      else if (f.sub)
        validate(cfg, path, *f.sub, issues);
      break;
    case FieldType::kPlugin:
      if (n.IsMap() && !n["type"] && f.default_value.IsDefined())
        cfg.set(join_path(path, "type"), YAML::Clone(f.default_value), Source{"default"});
      validate_plugin(cfg, path, f.plugin_kind, issues);
      break;
    case FieldType::kAny:
      break;
  }
}

}  // namespace

void validate(Config& cfg, const std::string& path, const Schema& schema, std::vector<ConfigIssue>& issues) {
  YAML::Node n = path.empty() ? cfg.root() : cfg.at(path);
  if (n.IsDefined() && !n.IsNull() && !n.IsMap()) {
    issues.push_back({cfg.where(path), path, "expected a mapping"});
    return;
  }
  if (!schema.is_open() && n.IsMap()) {
    auto known = schema.names();
    for (auto it = n.begin(); it != n.end(); ++it) {
      std::string key = it->first.as<std::string>();
      if (!schema.find(key)) {
        std::string p = join_path(path, key);
        issues.push_back({cfg.key_source(p).str(), p,
                          "unknown key '" + key + "'" + did_you_mean(key, known) +
                              (known.empty() ? "" : " (known: " + join(known, ", ") + ")")});
      }
    }
  }
  for (const auto& f : schema.fields()) validate_field(cfg, join_path(path, f.name), f, issues);
}

void throw_if_issues(const std::vector<ConfigIssue>& issues, const std::string& what) {
  if (issues.empty()) return;
  std::string msg = std::to_string(issues.size()) + (issues.size() == 1 ? " error" : " errors") + " in " + what + ":";
  for (const auto& i : issues) msg += "\n  " + i.str();
  throw Error(msg, ErrorCode::kConfig);
}

Schema& experiment_schema() {
  static Schema s = [] {
    Schema t;
    t.string("name", "experiment", "a short name for runs and logs");
    t.integer("seed", 1, 0, 2147483647, "random seed for everything the run draws");
    Field sweep{"sweep", FieldType::kMap, "ablation sweep (see `effort sweep`); ignored by single runs"};
    t.add(sweep);
    return t;
  }();
  return s;
}

bool add_experiment_section(Field field, const char* file, int line) {
  static std::map<std::string, std::string> where;
  const std::string here = registered_at(file, line);
  if (auto it = where.find(field.name); it != where.end())
    duplicate_registration("experiment section", field.name, it->second, here);
  where[field.name] = here;
  experiment_schema().add(std::move(field));
  return true;
}

void validate_experiment(Config& config) {
  std::vector<ConfigIssue> issues;
  validate(config, "", experiment_schema(), issues);
  throw_if_issues(issues, config.file().empty() ? "config" : config.file());
}

}  // namespace effort
