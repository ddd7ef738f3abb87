#include "framework/core/schema_reference.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"

namespace effort {

namespace {

/// A table cell: pipes escaped, line breaks folded.
std::string cell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string number_text(double v) { return significant(v, 10); }

/// A scalar as it would be written in YAML, numbers without the binary expansion's tail.
std::string scalar_text(const YAML::Node& n) {
  const std::string& v = n.Scalar();
  double d = 0;
  if (YAML::convert<double>::decode(n, d) && v.find_first_not_of("0123456789+-.eE") == std::string::npos)
    return number_text(d);
  return v.empty() ? "\"\"" : v;
}

std::string default_text(const Field& f) {
  const YAML::Node& n = f.default_value;
  if (!n.IsDefined()) return f.required ? "required" : "-";
  if (n.IsScalar()) {
    // Defaults under the shared data folder are found at run time: the reference names the folder,
    // not this machine's path to it.
    std::string v = scalar_text(n);
    const std::string shared = shared_data_dir();
    if (!shared.empty() && v.rfind(shared + "/", 0) == 0) v = "SHARED" + v.substr(shared.size());
    return "`" + v + "`";
  }
  if (n.IsSequence()) {
    std::vector<std::string> items;
    for (const auto& x : n) items.push_back(x.IsScalar() ? scalar_text(x) : "...");
    return "`[" + join(items, ", ") + "]`";
  }
  YAML::Emitter e;
  e << YAML::Flow << n;
  return "`" + std::string(e.c_str()) + "`";
}

std::string allowed_text(const Field& f) {
  std::vector<std::string> parts;
  if (!f.choices.empty()) parts.push_back("one of " + join(f.choices, ", "));
  if (f.min || f.max)
    parts.push_back("[" + (f.min ? number_text(*f.min) : std::string("-inf")) + ", " +
                    (f.max ? number_text(*f.max) : std::string("inf")) + "]");
  if (f.type == FieldType::kList && f.element != FieldType::kAny) parts.push_back("of " + to_string(f.element));
  if (f.min_items) parts.push_back("at least " + std::to_string(*f.min_items) + " item(s)");
  if (f.max_items) parts.push_back("at most " + std::to_string(*f.max_items) + " item(s)");
  if (!f.plugin_kind.empty()) parts.push_back("a `" + f.plugin_kind + "` plugin (`type:`)");
  return parts.empty() ? "-" : join(parts, "; ");
}

void field_rows(std::ostringstream& os, const Schema& schema, const std::string& prefix) {
  for (const Field& f : schema.fields()) {
    const std::string name = prefix.empty() ? f.name : prefix + "." + f.name;
    os << "| `" << name << "` | " << to_string(f.type) << " | " << cell(default_text(f)) << " | "
       << cell(allowed_text(f)) << " | " << cell(f.doc) << " |\n";
    if (f.type == FieldType::kMap && f.sub) field_rows(os, *f.sub, name);
  }
}

void table(std::ostringstream& os, const Schema& schema, const std::string& prefix) {
  if (schema.fields().empty()) {
    os << "No options.\n\n";
    return;
  }
  os << "| field | type | default | allowed | what it is |\n| --- | --- | --- | --- | --- |\n";
  field_rows(os, schema, prefix);
  if (schema.is_open()) os << "\nOther keys are accepted as they are.\n";
  os << "\n";
}

}  // namespace

std::string configuration_reference_markdown() {
  std::ostringstream os;
  os << "# Configuration reference\n\n"
     << "Written by `effort plugins --schema --markdown` from the schemas the code declares; a test keeps this\n"
     << "file equal to what the binary prints. An experiment file's sections come first, then every plugin an\n"
     << "experiment names by `type:`, kind by kind. SHARED is the data folder beside the checkout\n"
     << "(`../shared`, or `$EFFORT_SHARED`).\n\n"
     << "## Experiment file sections\n\n";
  table(os, experiment_schema(), "");
  for (const auto* r : registries::all()) {
    os << "## Plugins of kind `" << r->kind() << "`\n\n";
    for (const auto* p : r->list()) {
      os << "### `" << p->name << "`\n\n" << p->doc << "\n\n";
      table(os, p->schema, "");
    }
  }
  return os.str();
}

}  // namespace effort
