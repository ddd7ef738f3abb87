#include "tests/json_schema.h"

#include <sstream>

#include "framework/core/file_io.h"

namespace effort::test {
namespace {

std::string type_of(const Json& v) {
  if (v.is_number_integer()) return "integer";
  if (v.is_number()) return "number";
  return v.type_name();  // object, array, string, boolean, null
}

bool has_type(const Json& v, const std::string& type) {
  const std::string t = type_of(v);
  return t == type || (type == "number" && t == "integer");
}

}  // namespace

Json schema(const std::string& name) {
  return read_json_file(std::string(EFFORT_SOURCE_DIR) + "/tests/schemas/" + name + ".schema.json");
}

std::string schema_violation(const Json& doc, const Json& s, const std::string& at) {
  // {"$ref": "NAME"}: the shape another file defines (an interval, a Spearman test, ...).
  if (s.contains("$ref")) return schema_violation(doc, schema(s["$ref"].get<std::string>()), at);
  if (s.contains("type")) {
    const Json types = s["type"].is_array() ? s["type"] : Json::array({s["type"]});
    bool ok = false;
    for (const auto& t : types) ok = ok || has_type(doc, t.get<std::string>());
    if (!ok)
      return at + ": expected " + dump_json(s["type"]) + ", got " + type_of(doc) + " " + dump_json(doc).substr(0, 80);
  }
  if (s.contains("enum")) {
    bool ok = false;
    for (const auto& e : s["enum"]) ok = ok || e == doc;
    if (!ok) return at + ": " + dump_json(doc) + " is not one of " + dump_json(s["enum"]);
  }
  if (s.contains("minimum") && doc.is_number() && doc.get<double>() < s["minimum"].get<double>())
    return at + ": " + dump_json(doc) + " is below the minimum " + dump_json(s["minimum"]);
  if (doc.is_object()) {
    for (const auto& key : s.value("required", Json::array()))
      if (!doc.contains(key.get<std::string>()))
        return at + ": the required key '" + key.get<std::string>() + "' is missing";
    const Json props = s.value("properties", Json::object());
    for (const auto& [key, value] : doc.items()) {
      const std::string where = at + "." + key;
      if (props.contains(key)) {
        if (auto v = schema_violation(value, props[key], where); !v.empty()) return v;
      } else if (s.contains("additionalProperties")) {
        const Json& extra = s["additionalProperties"];
        if (extra.is_boolean() && !extra.get<bool>()) return where + ": a key the schema does not know";
        if (extra.is_object())
          if (auto v = schema_violation(value, extra, where); !v.empty()) return v;
      }
    }
  }
  if (doc.is_array() && s.contains("items"))
    for (size_t i = 0; i < doc.size(); ++i)
      if (auto v = schema_violation(doc[i], s["items"], at + "[" + std::to_string(i) + "]"); !v.empty()) return v;
  return "";
}

std::string file_schema_violation(const std::string& path, const std::string& name) {
  const Json s = schema(name);
  try {
    if (path.size() > 6 && path.compare(path.size() - 6, 6, ".jsonl") == 0) {
      std::istringstream in(read_file(path));
      std::string line;
      int n = 0;
      while (std::getline(in, line))
        if (auto v = schema_violation(parse_json(line, path + " line " + std::to_string(++n)), s, "$"); !v.empty())
          return path + " line " + std::to_string(n) + ": " + v;
      return n ? "" : path + ": no lines";
    }
    const std::string v = schema_violation(read_json_file(path), s);
    return v.empty() ? v : path + ": " + v;
  } catch (const std::exception& e) {
    return e.what();
  }
}

}  // namespace effort::test
