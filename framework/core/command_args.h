#pragma once
// A command line's flags: `--flag value`, `--flag=value` and switches, with clear errors (an unknown
// flag with the nearest known one, a missing value, a value out of its range). The CLI's commands
// and the evaluation protocols (whose flags are a Schema) read their arguments through it.
#include <map>
#include <set>
#include <string>
#include <vector>

#include "framework/core/schema.h"

namespace effort {

/// Parsed arguments: positionals, `--flag value` / `--flag=value` options and boolean switches.
class Args {
 public:
  /// `value_flags` take a value, `switches` do not; anything else starting with -- is an error.
  Args(const std::vector<std::string>& argv, const std::set<std::string>& value_flags,
       const std::set<std::string>& switches, const std::string& command);
  /// The flags `options` declares: a boolean field is a switch, every other field takes a value.
  Args(const std::vector<std::string>& argv, const Schema& options, const std::string& command);
  const std::vector<std::string>& positional() const { return positional_; }
  bool has(const std::string& flag) const;
  std::string get(const std::string& flag, const std::string& fallback = "") const;
  /// Every value given for a repeatable flag (e.g. --region a --region b).
  std::vector<std::string> all(const std::string& flag) const;
  std::string require(const std::string& flag) const;
  /// --flag as an integer in [lo, hi] (`fallback` when not given); an Error names the range.
  int integer(const std::string& flag, long fallback, long lo, long hi) const;
  /// With the options' schema (the constructor from a Schema): --flag with its declared default and
  /// range, or the range [lo, hi] a run narrows it to; number() and text() likewise.
  int integer(const std::string& flag) const;
  /// Whether the options' schema declares --flag.
  bool declares(const std::string& flag) const { return schema_ && schema_->find(flag); }
  int integer(const std::string& flag, long lo, long hi) const;
  double number(const std::string& flag) const;
  std::string text(const std::string& flag) const;
  const std::string& positional_at(size_t i, const std::string& what) const;

 private:
  std::string command_;
  std::vector<std::string> positional_;
  std::multimap<std::string, std::string> values_;
  std::set<std::string> switches_;
  const Schema* schema_ = nullptr;
  const Field& field(const std::string& flag) const;
};

}  // namespace effort
