#include "tools/effort/command.h"

#include <cstdlib>
#include <iterator>
#include <vector>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort::cli {

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& value_flags,
           const std::set<std::string>& switches, const std::string& command)
    : command_(command) {
  std::vector<std::string> known(value_flags.begin(), value_flags.end());
  known.insert(known.end(), switches.begin(), switches.end());
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      std::string flag = a.substr(2), value;
      bool inline_value = false;
      auto eq = flag.find('=');
      if (eq != std::string::npos) {
        value = flag.substr(eq + 1);
        flag = flag.substr(0, eq);
        inline_value = true;
      }
      if (value_flags.count(flag)) {
        if (!inline_value) {
          if (i + 1 >= argv.size()) throw Error(ErrorCode::kInvalidArgument, command_, "--" + flag + " needs a value");
          value = argv[++i];
        }
        values_.insert({flag, value});
      } else if (switches.count(flag)) {
        if (inline_value) throw Error(ErrorCode::kInvalidArgument, command_, "--" + flag + " takes no value");
        switches_.insert(flag);
      } else {
        std::string hint = did_you_mean(flag, known);
        throw Error(ErrorCode::kInvalidArgument, command_,
                    "unknown option --" + flag + (hint.empty() ? "" : hint) +
                        (known.empty() ? "" : " (options: --" + join(known, ", --") + ")"));
      }
    } else {
      positional_.push_back(a);
    }
  }
}

bool Args::has(const std::string& flag) const { return switches_.count(flag) || values_.count(flag); }

std::string Args::get(const std::string& flag, const std::string& fallback) const {
  // A flag given twice takes its last value, as most command lines do.
  auto range = values_.equal_range(flag);
  if (range.first == range.second) return fallback;
  return std::prev(range.second)->second;
}

std::vector<std::string> Args::all(const std::string& flag) const {
  std::vector<std::string> out;
  auto range = values_.equal_range(flag);
  for (auto it = range.first; it != range.second; ++it) out.push_back(it->second);
  return out;
}

int Args::integer(const std::string& flag, long fallback, long lo, long hi) const {
  long v = has(flag) ? parse_long(get(flag), "--" + flag) : fallback;
  if (v < lo || v > hi)
    throw Error(
        ErrorCode::kInvalidArgument, "--" + flag,
        std::to_string(v) + " is outside the allowed range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<int>(v);
}

std::string Args::require(const std::string& flag) const {
  if (!values_.count(flag)) throw Error(ErrorCode::kInvalidArgument, command_, "--" + flag + " is required");
  return get(flag);
}

const std::string& Args::positional_at(size_t i, const std::string& what) const {
  if (i >= positional_.size()) throw Error(ErrorCode::kInvalidArgument, command_, "missing " + what);
  return positional_[i];
}

namespace {
std::map<std::string, Command>& table() {
  static std::map<std::string, Command> t;
  return t;
}
}  // namespace

bool add_command(Command c, const char* file, int line) {
  static std::map<std::string, std::string> where;
  const std::string here = registered_at(file, line);
  if (auto it = where.find(c.name); it != where.end()) duplicate_registration("command", c.name, it->second, here);
  where[c.name] = here;
  table()[c.name] = std::move(c);
  return true;
}

const std::map<std::string, Command>& commands() { return table(); }

}  // namespace effort::cli
