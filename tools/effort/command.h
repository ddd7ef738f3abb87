#pragma once
// The `effort` CLI: each verb is a Command that registers itself in its own file.
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "framework/core/registration.h"

namespace effort::cli {

/// Parsed arguments: positionals, `--flag value` / `--flag=value` options and boolean switches.
class Args {
 public:
  /// `value_flags` take a value, `switches` do not; anything else starting with -- is an error.
  Args(const std::vector<std::string>& argv, const std::set<std::string>& value_flags,
       const std::set<std::string>& switches, const std::string& command);
  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& flag) const;
  std::string get(const std::string& flag, const std::string& fallback = "") const;
  /// Every value given for a repeatable flag (e.g. --region a --region b).
  std::vector<std::string> all(const std::string& flag) const;
  std::string require(const std::string& flag) const;
  /// --flag as an integer in [lo, hi] (`fallback` when not given); an Error names the range.
  int integer(const std::string& flag, long fallback, long lo, long hi) const;
  const std::string& positional_at(size_t i, const std::string& what) const;

 private:
  std::string command_;
  std::vector<std::string> positional_;
  std::multimap<std::string, std::string> values_;
  std::set<std::string> switches_;
};

/// One verb of the CLI ("config", "motion fk", "data prepare", ...).
struct Command {
  std::string name, summary, usage;
  std::function<int(const std::vector<std::string>&)> run;
};

/// Registers `c` (EFFORT_COMMAND); a name registered twice is duplicate_registration's error.
bool add_command(Command c, const char* file = "", int line = 0);
const std::map<std::string, Command>& commands();

}  // namespace effort::cli

#define EFFORT_COMMAND(...) \
  EFFORT_AT_LOAD(::effort::cli::add_command(::effort::cli::Command{__VA_ARGS__}, __FILE__, __LINE__))
