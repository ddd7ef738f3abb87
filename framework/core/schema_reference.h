#pragma once
// The configuration reference as Markdown, written from the schemas themselves: every section of
// an experiment file and every registered plugin, each field with its type, default, range or
// choices and doc. `effort plugins --schema --markdown` prints it; docs/reference/configuration.md
// is its checked-in copy, kept current by a test.
#include <string>

namespace effort {

/// The reference of everything registered in this binary.
std::string configuration_reference_markdown();

}  // namespace effort
