#pragma once
// The file formats' schemas (tests/schemas/NAME.schema.json, a subset of JSON Schema: type,
// required, properties, additionalProperties, items, enum, minimum, and $ref naming another
// schema file) and the check of a document
// against one. Every JSON file the project writes has a schema, checked on a real file.
#include <string>

#include "framework/core/json.h"

namespace effort::test {

/// The schema tests/schemas/NAME.schema.json.
Json schema(const std::string& name);
/// Where `doc` breaks `schema` ("$.rows[0].fid.mean: expected number, got string"), "" if nowhere.
std::string schema_violation(const Json& doc, const Json& schema, const std::string& at = "$");
/// The violation of the file at `path` (or of each line, for a .jsonl) against schema `name`.
std::string file_schema_violation(const std::string& path, const std::string& name);

}  // namespace effort::test
