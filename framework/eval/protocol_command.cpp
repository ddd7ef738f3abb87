#include "framework/eval/protocol_command.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/strings.h"

namespace effort {
namespace {

std::map<std::string, ProtocolCommand>& table() {
  static std::map<std::string, ProtocolCommand> t;
  return t;
}

std::string value_text(const YAML::Node& n) {
  std::ostringstream os;
  os << n;
  return os.str();
}

}  // namespace

namespace protocols {

bool add_command(ProtocolCommand c, const char* file, int line) {
  if (auto it = table().find(c.name); it != table().end())
    duplicate_registration("evaluation protocol command", c.name, registered_at(it->second.file, it->second.line),
                           registered_at(file, line));
  c.file = file;
  c.line = line;
  const std::string name = c.name;
  table().emplace(name, std::move(c));
  return true;
}

std::vector<const ProtocolCommand*> commands() {
  std::vector<const ProtocolCommand*> out;
  for (const auto& [name, c] : table()) out.push_back(&c);
  return out;
}

const ProtocolCommand* command(const std::string& name) {
  auto it = table().find(name);
  return it == table().end() ? nullptr : &it->second;
}

}  // namespace protocols

std::string protocol_usage(const ProtocolCommand& c) {
  // What a flag's value is: the doc's own word for it ("DIR: ..."), else its kind.
  auto placeholder = [](const Field& f) -> std::string {
    const size_t colon = f.doc.find(':');
    const std::string word = colon == std::string::npos ? "" : f.doc.substr(0, colon);
    const bool upper = !word.empty() && std::none_of(word.begin(), word.end(), [](char ch) {
      return std::islower(static_cast<unsigned char>(ch)) || ch == ' ';
    });
    if (upper) return word;
    return f.type == FieldType::kInt ? "N" : f.type == FieldType::kFloat ? "X" : "VALUE";
  };
  auto number = [](double v) {
    std::ostringstream os;
    if (v == static_cast<double>(static_cast<long>(v)))
      os << static_cast<long>(v);
    else
      os << v;
    return os.str();
  };
  std::string synopsis = "effort eval " + c.name, flags;
  for (const Field& f : c.options.fields()) {
    std::string shown = f.default_value.IsDefined() ? value_text(f.default_value) : "";
    if (shown == "\"\"") shown.clear();
    if (f.type == FieldType::kBool)
      synopsis += " [--" + f.name + "]";
    else if (f.required)
      synopsis += " --" + f.name + " " + placeholder(f);
    else
      synopsis += " [--" + f.name + " " + (shown.empty() ? placeholder(f) : shown) + "]";
    std::string range;
    if (f.min && f.max) range = " [" + number(*f.min) + ", " + number(*f.max) + "]";
    if (!f.choices.empty()) range = " (one of: " + join(f.choices, ", ") + ")";
    flags += "\n  --" + f.name + ": " + f.doc + range;
  }
  // A protocol that samples a run takes overrides of the run's sampling settings.
  if (c.options.find("run")) synopsis += " [sampling.KEY=VALUE ...]";
  return synopsis + "\n\n" + c.about + "\n" + flags;
}

void write_protocol_result(const Args& args, const std::string& name, const Json& result) {
  const std::string out = args.require("out");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error(ErrorCode::kIo, out, "cannot create the output folder: " + ec.message());
  const std::string json = dump_json(result);
  write_file_atomic(out + "/" + name + ".json", json + "\n");
  if (args.has("json")) std::printf("%s\n", json.c_str());
  log::info("wrote ", out, "/", name, ".json");
}

std::string split_flag(const Args& args, const std::string& flag, const std::string& fallback) {
  std::string s = args.get(flag, fallback);
  if (s == "dev") s = "val";
  if (s != "train" && s != "val" && s != "test" && s != "comp" && s != "all")
    throw Error(ErrorCode::kInvalidArgument, "--" + flag,
                "'" + args.get(flag, fallback) + "' is not one of: dev (= val), test, comp, train, val, all");
  return s;
}

Schema& optional_number(Schema& s, const std::string& name, const std::string& doc) {
  Field f{name, FieldType::kFloat, doc};
  return s.add(f);
}

Schema& number_flag(Schema& s, const std::string& name, double def, const std::string& doc) {
  Field f{name, FieldType::kFloat, doc};
  f.default_value = YAML::Node(def);
  return s.add(f);
}

Schema& integer_flag(Schema& s, const std::string& name, long lo, long hi, const std::string& doc) {
  Field f{name, FieldType::kInt, doc};
  f.min = static_cast<double>(lo);
  f.max = static_cast<double>(hi);
  return s.add(f);
}

Schema& text_flag(Schema& s, const std::string& name, const std::string& doc) {
  return s.add(Field{name, FieldType::kString, doc});
}

Schema& required_flag(Schema& s, const std::string& name, const std::string& doc) {
  Field f{name, FieldType::kString, doc};
  f.required = true;
  return s.add(f);
}

Schema& common_flag(Schema& s, const std::string& name) {
  if (name == "run") return required_flag(s, "run", "DIR: the trained run");
  if (name == "out") return required_flag(s, "out", "OUT: the folder the result is written to");
  if (name == "evaluator")
    return required_flag(s, "evaluator", "DIR: the text-motion evaluator (`effort train-evaluator`)");
  if (name == "steps") return s.integer("steps", 50, 1, 1000, "DDIM steps (at most the run's diffusion steps)");
  if (name == "frames")
    return s.integer("frames", 120, 8, 1000, "the length of every motion (within the run's limits)");
  if (name == "batch") return s.integer("batch", 8, 1, 256, "requests sampled together (results do not depend on it)");
  if (name == "threads") return s.integer("threads", 0, 0, 1024, "torch threads (0: all cores)");
  if (name == "data") return s.string("data", "", "the prepared data folder (default: the run's data.root)");
  if (name == "split") return text_flag(s, "split", "the split scored: dev (= val), test, comp, train, val or all");
  if (name == "effort-guidance")
    return optional_number(s, "effort-guidance", "w_e of every request (default: the run's)");
  if (name == "effort-term")
    return optional_number(s, "effort-term", "the differentiable effort term's weight, 0..1 (default: the run's)");
  if (name == "json") return s.boolean("json", false, "print the result file");
  throw Error(ErrorCode::kInternal, name, "not a flag every protocol declares the same way");
}

Schema sampling_protocol_flags(int seeds) {
  Schema s;
  common_flag(s, "run");
  common_flag(s, "out");
  s.integer("seeds", seeds, 1, 100, "sampling seeds per point");
  for (const char* f : {"steps", "frames", "batch", "threads", "effort-guidance", "effort-term", "json"})
    common_flag(s, f);
  return s;
}

}  // namespace effort
