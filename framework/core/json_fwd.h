#pragma once
// The project's JSON document type, declared without the library's full header: what a header
// needs to name it (framework/core/json.h has the functions that build, read and write it).
#include <nlohmann/json_fwd.hpp>

namespace effort {

/// A JSON document whose objects keep the order their keys were written in, so a file reads the
/// way the code that builds it does.
using Json = nlohmann::ordered_json;

}  // namespace effort
