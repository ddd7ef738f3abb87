// effort plugins [KIND]: what is registered in this binary.
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/schema_reference.h"
#include "framework/core/strings.h"
#include "tools/effort/command.h"

namespace effort::cli {
namespace {

int run_plugins(const std::vector<std::string>& argv) {
  Args args(argv, {}, {"schema", "markdown"}, "plugins");
  if (args.has("markdown")) {
    if (!args.has("schema") || !args.positional().empty())
      throw Error(ErrorCode::kInvalidArgument, "plugins",
                  "--markdown prints the whole configuration reference: give it with --schema and no kind");
    std::printf("%s", configuration_reference_markdown().c_str());
    return 0;
  }
  std::vector<std::string> kinds;
  for (auto* r : registries::all()) kinds.push_back(r->kind());
  std::string only = args.positional().empty() ? "" : args.positional()[0];
  if (!only.empty() && !registries::find(only))
    throw Error(
        ErrorCode::kInvalidArgument, "plugins",
        "unknown plugin kind '" + only + "'" + did_you_mean(only, kinds) + " (kinds: " + join(kinds, ", ") + ")");
  for (auto* r : registries::all()) {
    if (!only.empty() && r->kind() != only) continue;
    std::printf("%s:\n", r->kind().c_str());
    for (const auto* p : r->list()) {
      std::printf("  %-20s %s\n", p->name.c_str(), p->doc.c_str());
      if (args.has("schema"))
        for (const auto& f : p->schema.fields())
          std::printf("      %-18s %-8s %s\n", f.name.c_str(), to_string(f.type).c_str(), f.doc.c_str());
    }
  }
  return 0;
}

}  // namespace
EFFORT_COMMAND("plugins", "list registered plugins (optionally of one kind)",
               "effort plugins [KIND] [--schema]\n"
               "effort plugins --schema --markdown   the configuration reference (docs/reference/configuration.md)",
               run_plugins);
}  // namespace effort::cli
