// effort: effort-guided human motion diffusion. One binary, one verb per task.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/malloc_tuning.h"
#include "framework/core/plugin_library.h"
#include "framework/core/strings.h"
#include "framework/model/tensor_block_cache.h"
#include "tools/effort/command.h"

namespace {

void usage() {
  std::printf("usage: effort <command> [args]\n\ncommands:\n");
  size_t width = 0;
  for (const auto& kv : effort::cli::commands()) width = std::max(width, kv.first.size());
  for (const auto& [name, c] : effort::cli::commands())
    std::printf("  %-*s  %s\n", static_cast<int>(width), name.c_str(), c.summary.c_str());
  std::printf("\n`effort help <command>` shows a command's usage.\n");
}

}  // namespace

int main(int argc, char** argv) {
  effort::keep_tensor_memory_in_process();
  effort::install_tensor_block_cache();
  std::vector<std::string> args(argv + 1, argv + argc);
  // Plugin libraries first (EFFORT_PLUGIN_PATH, then each `--plugin LIB`, a flag of every
  // command): their plugins, sections and commands are there before anything is parsed.
  try {
    effort::load_plugin_path_from_environment();
    for (size_t i = 0; i < args.size();) {
      if (args[i] == "--plugin" || args[i].rfind("--plugin=", 0) == 0) {
        const bool joined = args[i] != "--plugin";
        if (!joined && i + 1 >= args.size())
          throw effort::Error(effort::ErrorCode::kInvalidArgument, "--plugin", "needs a library path");
        const std::string loaded =
            effort::load_plugin_library(joined ? args[i].substr(9) : args[i + 1], "--plugin").path;
        // The processes this one starts (training ranks, sweep points, evaluations) load it too.
        const char* path = std::getenv("EFFORT_PLUGIN_PATH");
        setenv("EFFORT_PLUGIN_PATH", (path && *path ? std::string(path) + ":" : std::string()).append(loaded).c_str(),
               1);
        args.erase(args.begin() + static_cast<long>(i), args.begin() + static_cast<long>(i + (joined ? 1 : 2)));
      } else {
        ++i;
      }
    }
  } catch (const effort::Error& e) {
    effort::log::error(e.what());
    return e.exit_code();
  }
  effort::cli::add_protocol_commands();
  const auto& cmds = effort::cli::commands();
  if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    if (args.size() >= 2) {
      std::string name = args[1] + (args.size() >= 3 ? " " + args[2] : "");
      auto it = cmds.find(name);
      if (it == cmds.end()) it = cmds.find(args[1]);
      if (it != cmds.end()) {
        std::printf("usage: %s\n\n%s\n", it->second.usage.c_str(), it->second.summary.c_str());
        return 0;
      }
      // A group's first word ("effort help data") shows the usage of each command in it.
      bool group = false;
      for (const auto& [n, c] : cmds)
        if (n.rfind(args[1] + " ", 0) == 0) {
          std::printf("usage: %s\n  %s\n\n", c.usage.c_str(), c.summary.c_str());
          group = true;
        }
      if (group) return 0;
      std::vector<std::string> names;
      for (const auto& kv : cmds) names.push_back(kv.first);
      std::fprintf(stderr, "effort help: unknown command '%s'%s\n", name.c_str(),
                   effort::did_you_mean(name, names).c_str());
      return 2;
    }
    usage();
    return args.empty() ? 2 : 0;
  }
  // Two-word verbs ("motion fk", "data prepare") first, then one-word verbs.
  const effort::cli::Command* cmd = nullptr;
  size_t consumed = 0;
  if (args.size() >= 2) {
    auto it = cmds.find(args[0] + " " + args[1]);
    if (it != cmds.end()) {
      cmd = &it->second;
      consumed = 2;
    }
  }
  if (!cmd) {
    auto it = cmds.find(args[0]);
    if (it != cmds.end()) {
      cmd = &it->second;
      consumed = 1;
    }
  }
  if (!cmd) {
    std::vector<std::string> names;
    for (const auto& kv : cmds) names.push_back(kv.first);
    std::string guess = args[0] + (args.size() >= 2 ? " " + args[1] : "");
    std::fprintf(stderr, "effort: unknown command '%s'%s\n\n", guess.c_str(),
                 effort::did_you_mean(guess, names).c_str());
    usage();
    return 2;
  }
  std::vector<std::string> rest(args.begin() + static_cast<long>(consumed), args.end());
  for (size_t i = 0; i < rest.size(); ++i)
    // Not when it is the value of a flag (`--prompt -h`).
    if ((rest[i] == "--help" || rest[i] == "-h") &&
        (i == 0 || rest[i - 1].rfind("--", 0) != 0 || rest[i - 1].find('=') != std::string::npos)) {
      std::printf("usage: %s\n\n%s\n", cmd->usage.c_str(), cmd->summary.c_str());
      return 0;
    }
  try {
    return cmd->run(rest);
  } catch (const effort::Error& e) {
    effort::log::error(e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    effort::log::error("internal error: ", e.what());
    return 1;
  }
}
