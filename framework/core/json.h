#pragma once
// The project's one JSON library (nlohmann/json) for every JSON file it writes and reads: eval
// results, sweep records, reports, training metrics and the HTTP API's own answers.
#include <nlohmann/json.hpp>
#include <string>

#include "framework/core/json_fwd.h"

namespace effort {

/// Parses `text`; malformed JSON is an Error naming `what` and the byte where parsing stopped.
Json parse_json(const std::string& text, const std::string& what);
/// Reads and parses a JSON file (a missing file is an Error naming the path).
Json read_json_file(const std::string& path);
/// Writes `doc` atomically with a final newline: on one line (-1, the default: files for programs,
/// one `jq` away from readable), or `indent` spaces per level.
void write_json_file(const std::string& path, const Json& doc, int indent = -1);
/// `doc` as text the way write_json_file writes it (one line for -1), without the newline.
std::string dump_json(const Json& doc, int indent = -1);
/// `v`, or null when it is not finite (NaN and infinities are not JSON).
Json json_number(double v);
/// The number at `key` of `obj`, NaN where the key is absent, null or not a number: how a reader
/// takes a value a writer may have left undefined (nlohmann's value() throws on a null).
double json_double(const Json& obj, const char* key);
/// The string at `key` of `obj`, or `fallback` where it is absent or not a string.
std::string json_text(const Json& obj, const char* key, const std::string& fallback = "");

}  // namespace effort
