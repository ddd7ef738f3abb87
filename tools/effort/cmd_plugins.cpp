// effort plugins [KIND]: what is registered in this binary and the plugin libraries loaded into it.
#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/plugin_library.h"
#include "framework/core/registry.h"
#include "framework/core/schema_reference.h"
#include "framework/core/strings.h"
#include "framework/plugin_testing/plugin_kit.h"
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
      std::printf("  %-20s %s%s\n", p->name.c_str(), p->doc.c_str(),
                  p->library.empty() ? "" : ("  [from " + p->library + "]").c_str());
      if (args.has("schema"))
        for (const auto& f : p->schema.fields())
          std::printf("      %-18s %-8s %s\n", f.name.c_str(), to_string(f.type).c_str(), f.doc.c_str());
    }
  }
  for (const PluginLibrary& l : loaded_plugin_libraries())
    std::printf("library %s (sha256 %s, %d registrations)\n", l.path.c_str(), l.digest.c_str(), l.registrations);
  return 0;
}

}  // namespace
EFFORT_COMMAND("plugins", "list registered plugins (optionally of one kind)",
               "effort plugins [KIND] [--schema] [--plugin LIB ...]\n"
               "effort plugins --schema --markdown   the configuration reference (docs/reference/configuration.md)",
               run_plugins);
}  // namespace effort::cli

namespace effort::cli {
namespace {

// The plugins `plugins check` looks at by default: those of the libraries loaded, or, with none,
// every plugin of the kinds the kit checks.
std::vector<std::pair<std::string, std::string>> default_checks() {
  std::vector<std::pair<std::string, std::string>> all, from_libraries;
  for (const std::string& kind : kit_kinds())
    for (const PluginInfo* p : registries::find(kind)->list()) {
      all.push_back({kind, p->name});
      if (!p->library.empty()) from_libraries.push_back({kind, p->name});
    }
  return loaded_plugin_libraries().empty() ? all : from_libraries;
}

int run_plugins_check(const std::vector<std::string>& argv) {
  Args args(argv, {}, {}, "plugins check");
  std::vector<std::pair<std::string, std::string>> targets;
  std::vector<std::string> overrides;
  for (const std::string& p : args.positional()) {
    if (p.find('=') != std::string::npos) {
      overrides.push_back(p);
      continue;
    }
    const size_t slash = p.find('/');
    if (slash == std::string::npos)
      throw Error(ErrorCode::kInvalidArgument, p,
                  "name a plugin as KIND/NAME (kinds: " + join(kit_kinds(), ", ") + ")");
    targets.push_back({p.substr(0, slash), p.substr(slash + 1)});
  }
  if (targets.empty()) targets = default_checks();
  int broken = 0, unchecked = 0;
  for (const auto& [kind, name] : targets) {
    const auto failures = check_plugin_contract(kind, name, overrides);
    if (failures.empty()) {
      std::printf("ok      %s/%s\n", kind.c_str(), name.c_str());
    } else if (failures.size() == 1 && failures[0].check == "needs") {
      ++unchecked;
      std::printf("NEEDS   %s/%s: %s\n        (give the setting as KEY=VALUE after the name)\n", kind.c_str(),
                  name.c_str(), failures[0].message.c_str());
    } else {
      ++broken;
      std::printf("BROKEN  %s/%s\n%s", kind.c_str(), name.c_str(), describe(kind, name, failures).c_str());
    }
  }
  std::printf("%zu plugin(s) checked, %d broken", targets.size() - unchecked, broken);
  if (unchecked) std::printf(", %d not checked for want of a setting", unchecked);
  std::printf("\n");
  return broken ? 1 : 0;
}

}  // namespace
EFFORT_COMMAND("plugins check",
               "run the conformance kit on plugins (conditioning, denoiser, vae, text, evaluator, dataset): schema, "
               "shapes, padding, rows, seed, gradients, save/load, inference, data-parallel on 2 ranks",
               "effort plugins check [KIND/NAME ...] [KEY=VALUE ...] [--plugin LIB ...]\n\n"
               "  Without names: the plugins of the libraries loaded (--plugin, EFFORT_PLUGIN_PATH), or every\n"
               "  plugin of the kinds the kit checks when none is loaded. KEY=VALUE changes the small config\n"
               "  the kit builds them from (text.weights=clip_text.pt, data.root=FOLDER: what no default can\n"
               "  give). Exit 1 if any breaks its contract.",
               run_plugins_check);
}  // namespace effort::cli
