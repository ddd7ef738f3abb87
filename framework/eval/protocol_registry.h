#pragma once
// The evaluation protocols, registered like every other plugin kind: each says, next to the code
// that writes its result, what it is called (`effort eval NAME`, OUT/NAME.json), which of a
// sweep's forwarded flags it takes, and the columns it contributes to `effort eval report`'s
// tables. `effort sweep --eval` and `effort eval report` ask this registry; the protocol's run is
// the CLI command `eval NAME` (a test checks that the two lists agree).
#include <functional>
#include <initializer_list>
#include <set>
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/core/registration.h"
#include "framework/core/schema.h"

namespace effort {

/// The columns one protocol adds to one of the report's tables ("control", "selectivity",
/// "elasticity", "quality"; see framework/eval/report.cpp).
struct ReportColumns {
  std::string table;
  int order = 0;  // where its columns go among the table's others (smaller first)
  std::vector<std::string> headers;
  /// The cells of a point's row(s) from its evaluation file (null when the point has
  /// none: every cell "-"). A protocol with several rows per point (the quality table's real,
  /// reconstructed and generated motions) returns one per row; every row has headers.size() cells.
  std::function<std::vector<std::vector<std::string>>(const Json& eval)> rows;
};

/// One protocol.
struct ProtocolInfo {
  std::string name;     // its summary and usage are the CLI command's (`effort help`)
  bool per_run = true;  // false: it needs no trained run, so a sweep cannot run it per point
  /// The sweep flags it takes: "prompts" (--eval-prompts), "limit" (--eval-limit), "evaluator"
  /// (--eval-evaluator, required).
  std::set<std::string> sweep_flags;
  std::vector<ReportColumns> report;
  const char* file = "";
  int line = 0;
};

namespace protocols {
bool add(ProtocolInfo info, const char* file, int line);
/// Every protocol, by name.
std::vector<const ProtocolInfo*> all();
const ProtocolInfo* find(const std::string& name);
/// The protocol or an Error naming `where`, the known protocols and the nearest one.
const ProtocolInfo& get(const std::string& name, const std::string& where);
}  // namespace protocols

/// The number at a path of keys of an evaluation file, with `digits` decimals, or "-" where the
/// file or the key is absent (the report's cells).
std::string report_number(const Json& root, std::initializer_list<const char*> path, int digits);

}  // namespace effort

/// Registers a protocol (a ProtocolInfo expression); one statement next to its result's code.
#define EFFORT_PROTOCOL(INFO) EFFORT_AT_LOAD(::effort::protocols::add(INFO, __FILE__, __LINE__))
