#include "framework/core/json.h"

#include <cctype>
#include <cmath>
#include <limits>
#include <string>

#include "framework/core/error.h"
#include "framework/core/file_io.h"

namespace effort {

namespace {

/// `text` with the bare nan, -nan, inf and -inf values that the project's writers put in before
/// they used a JSON library (streamed doubles) replaced by null; strings are left alone.
std::string non_finite_to_null(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size())
        out += text[++i];
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    bool replaced = false;
    for (const char* token : {"-nan", "nan", "-inf", "inf"}) {
      const size_t n = std::char_traits<char>::length(token);
      if (text.compare(i, n, token) == 0 &&
          (i + n == text.size() || !std::isalnum(static_cast<unsigned char>(text[i + n])))) {
        out += "null";
        i += n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  return out;
}

}  // namespace

Json parse_json(const std::string& text, const std::string& what) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    // A file from before the JSON library, with a non-finite number written as nan: still read.
    Json legacy = Json::parse(non_finite_to_null(text), nullptr, false);
    if (!legacy.is_discarded()) return legacy;
    // nlohmann's message already says where ("at line 3, column 7"); keep it, name the file.
    throw Error(ErrorCode::kInvalidArgument, what, std::string("malformed JSON: ") + e.what());
  }
}

Json read_json_file(const std::string& path) { return parse_json(read_file(path), path); }

std::string dump_json(const Json& doc, int indent) {
  // Replace, not throw, on invalid UTF-8 in a string (a caption from a user file).
  return doc.dump(indent, ' ', false, Json::error_handler_t::replace);
}

void write_json_file(const std::string& path, const Json& doc, int indent) {
  write_file_atomic(path, dump_json(doc, indent) + "\n");
}

Json json_number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

std::string json_text(const Json& obj, const char* key, const std::string& fallback) {
  if (!obj.is_object()) return fallback;
  const auto it = obj.find(key);
  return it != obj.end() && it->is_string() ? it->get<std::string>() : fallback;
}

double json_double(const Json& obj, const char* key) {
  if (!obj.is_object()) return std::numeric_limits<double>::quiet_NaN();
  const auto it = obj.find(key);
  if (it == obj.end() || !it->is_number()) return std::numeric_limits<double>::quiet_NaN();
  return it->get<double>();
}

}  // namespace effort
