#pragma once
// A protocol's command, `effort eval NAME`: its flags as a Schema and its run, registered next to
// the run's code (EFFORT_PROTOCOL_COMMAND). The CLI runs every protocol through one generic
// command, and a command's usage lists its flags from that schema.
#include <functional>
#include <string>
#include <vector>

#include "framework/core/command_args.h"
#include "framework/core/json_fwd.h"
#include "framework/core/registration.h"
#include "framework/core/schema.h"

namespace effort {

/// One protocol's command.
struct ProtocolCommand {
  std::string name;     // the protocol's (framework/eval/protocol_registry.h)
  std::string summary;  // one line (`effort help`)
  std::string about;    // what it does and what it writes, after the flags in its usage
  Schema options;       // its flags: a boolean field is a switch, every other takes a value
  std::function<int(const Args&)> run;
  std::string file;
  int line = 0;
};

namespace protocols {
bool add_command(ProtocolCommand c, const char* file, int line);
/// Every protocol's command, by name.
std::vector<const ProtocolCommand*> commands();
const ProtocolCommand* command(const std::string& name);
}  // namespace protocols

/// "effort eval NAME" and each flag with its value's kind and default, then `about` and each
/// flag's doc and range.
std::string protocol_usage(const ProtocolCommand& c);

/// Writes OUT/NAME.json (--out, created) and prints it with --json.
void write_protocol_result(const Args& args, const std::string& name, const Json& result);

/// --FLAG as a split name: dev (= val), test, comp, train, val or all.
std::string split_flag(const Args& args, const std::string& flag, const std::string& fallback);

/// The flags of every protocol that samples a run: --run, --out, --seeds (default `seeds`),
/// --steps, --frames, --batch, --threads, --effort-guidance, --effort-term and --json.
Schema sampling_protocol_flags(int seeds);
/// Adds the one declaration of a flag several protocols share: run, out, evaluator, steps, frames,
/// batch, threads, data, split, effort-guidance, effort-term or json.
Schema& common_flag(Schema& s, const std::string& name);
/// A number flag with no default (unset: the run's own setting).
Schema& optional_number(Schema& s, const std::string& name, const std::string& doc);
/// A number flag with a default and no range.
Schema& number_flag(Schema& s, const std::string& name, double def, const std::string& doc);
/// An integer flag in [lo, hi] whose default the run decides (a run's setting, another flag).
Schema& integer_flag(Schema& s, const std::string& name, long lo, long hi, const std::string& doc);
/// A value flag with no default; `doc` starts with what its value is ("DIR: ...").
Schema& text_flag(Schema& s, const std::string& name, const std::string& doc);
/// The same, marked required in the usage (the run says so with Args::require).
Schema& required_flag(Schema& s, const std::string& name, const std::string& doc);

}  // namespace effort

/// Registers a protocol's command (a ProtocolCommand's fields but file and line), one statement
/// next to its run.
#define EFFORT_PROTOCOL_COMMAND(...) \
  EFFORT_AT_LOAD(::effort::protocols::add_command(::effort::ProtocolCommand{__VA_ARGS__}, __FILE__, __LINE__))
