#pragma once
// The `effort` CLI: each verb is a Command that registers itself in its own file.
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "framework/core/command_args.h"
#include "framework/core/registration.h"

namespace effort::cli {

/// One verb of the CLI ("config", "motion fk", "data prepare", ...).
struct Command {
  std::string name, summary, usage;
  std::function<int(const std::vector<std::string>&)> run;
};

/// Registers `c` (EFFORT_COMMAND); a name registered twice is duplicate_registration's error.
bool add_command(Command c, const char* file = "", int line = 0);
const std::map<std::string, Command>& commands();
/// Adds `eval NAME` for every evaluation protocol's command (framework/eval/protocol_command.h):
/// called once by main, after every registration has run.
void add_protocol_commands();

}  // namespace effort::cli

#define EFFORT_COMMAND(...) \
  EFFORT_AT_LOAD(::effort::cli::add_command(::effort::cli::Command{__VA_ARGS__}, __FILE__, __LINE__))
