#include "framework/core/command_args.h"

#include <iterator>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort {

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

std::set<std::string> value_flags_of(const Schema& s) {
  std::set<std::string> out;
  for (const Field& f : s.fields())
    if (f.type != FieldType::kBool) out.insert(f.name);
  return out;
}

std::set<std::string> switches_of(const Schema& s) {
  std::set<std::string> out;
  for (const Field& f : s.fields())
    if (f.type == FieldType::kBool) out.insert(f.name);
  return out;
}

}  // namespace

Args::Args(const std::vector<std::string>& argv, const Schema& options, const std::string& command)
    : Args(argv, value_flags_of(options), switches_of(options), command) {
  schema_ = &options;
}

const Field& Args::field(const std::string& flag) const {
  const Field* f = schema_ ? schema_->find(flag) : nullptr;
  if (!f) throw Error(ErrorCode::kInternal, command_, "--" + flag + " is not one of its declared options");
  return *f;
}

int Args::integer(const std::string& flag) const {
  const Field& f = field(flag);
  return integer(flag, f.default_value.as<long>(), static_cast<long>(*f.min), static_cast<long>(*f.max));
}

int Args::integer(const std::string& flag, long lo, long hi) const {
  return integer(flag, field(flag).default_value.as<long>(), lo, hi);
}

double Args::number(const std::string& flag) const {
  const Field& f = field(flag);
  const double v = has(flag) ? parse_double(get(flag), "--" + flag) : f.default_value.as<double>();
  if ((f.min && v < *f.min) || (f.max && v > *f.max) || !(v == v)) {
    std::ostringstream lo, hi, got;
    lo << *f.min, hi << *f.max, got << v;
    throw Error(ErrorCode::kInvalidArgument, "--" + flag,
                got.str() + " is outside the allowed range [" + lo.str() + ", " + hi.str() + "]");
  }
  return v;
}

std::string Args::text(const std::string& flag) const {
  const Field& f = field(flag);
  return get(flag, f.default_value.IsDefined() ? f.default_value.as<std::string>() : "");
}

}  // namespace effort
