#include "framework/plugin_testing/kit_checks.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort::kit {

std::string number_text(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

double max_difference(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<double>(); }

void check_schema(const Config& config, const std::string& section, const Schema& schema, bool open, Failures& out) {
  for (const Field& f : schema.fields()) {
    if (trim(f.doc).empty()) out.push_back({"schema", "field '" + f.name + "' has no doc"});
    std::string bad;
    const bool number = f.type == FieldType::kInt || f.type == FieldType::kFloat;
    if (number && f.max)
      bad = number_text(*f.max + 1);
    else if (number && f.min)
      bad = number_text(*f.min - 1);
    else if (f.type == FieldType::kString && !f.choices.empty())
      bad = "not-one-of-the-choices";
    else if (f.type == FieldType::kBool)
      bad = "[not, a, boolean]";
    if (bad.empty()) continue;
    Config c = config;
    const std::string path = section + "." + f.name;
    c.apply_override(path + "=" + bad);
    std::vector<ConfigIssue> issues;
    Schema s = schema;
    s.open(open);
    validate(c, section, s, issues);
    bool named = false;
    for (const ConfigIssue& i : issues) named = named || i.path == path || i.str().find(f.name) != std::string::npos;
    if (!named)
      out.push_back({"schema", path + "=" + bad + " is out of its range but validates without an error naming it"});
  }
}

bool same_parameters(torch::nn::Module& a, torch::nn::Module& b, std::string* which) {
  const auto pa = a.named_parameters(), pb = b.named_parameters();
  for (const auto& p : pa)
    if (!pb.contains(p.key()) || !torch::equal(p.value(), pb[p.key()])) {
      *which = p.key();
      return false;
    }
  return true;
}

void check_seed(const std::function<std::shared_ptr<torch::nn::Module>(uint64_t seed)>& build, Failures& out) {
  auto a = build(7), b = build(7);
  std::string which;
  if (!same_parameters(*a, *b, &which))
    out.push_back({"seed", "parameter '" + which + "' differs between two constructions under one torch seed"});
}

bool save_into(torch::nn::Module& m, torch::nn::Module& fresh, Failures& out) {
  torch::serialize::OutputArchive saved;
  m.save(saved);
  std::ostringstream bytes;
  saved.save_to(bytes);
  try {
    torch::serialize::InputArchive in;
    std::istringstream read(bytes.str());
    in.load_from(read);
    fresh.load(in);
  } catch (const std::exception& e) {
    out.push_back({"save_load", std::string("loading what it saved failed: ") + e.what()});
    return false;
  }
  return true;
}

const std::vector<std::string>& kit_captions() {
  static const std::vector<std::string> captions = {"a person waves both hands", "someone walks forward slowly",
                                                    "a man kicks with the left leg", "a person jumps and waves"};
  return captions;
}

bool build_or_report(const std::function<void()>& build, Failures& out) {
  try {
    build();
    return true;
  } catch (const Error& e) {
    out.push_back({e.code() == ErrorCode::kConfig ? "needs" : "build",
                   std::string("cannot be built from its defaults: ") + e.what()});
  } catch (const std::exception& e) {
    out.push_back({"build", std::string("cannot be built from its defaults: ") + e.what()});
  }
  return false;
}

ScratchDir::ScratchDir(const std::string& what) {
  static std::atomic<int> n{0};
  path = (std::filesystem::temp_directory_path() /
          ("effort-kit-" + what + "-" + std::to_string(::getpid()) + "-" + std::to_string(n.fetch_add(1))))
             .string();
  std::filesystem::create_directories(path);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path, ec);
}

const PluginInfo& registered(const std::string& kind, const std::string& name) {
  RegistryBase* r = registries::find(kind);
  const PluginInfo* info = r ? r->find(name) : nullptr;
  if (!info) throw Error(ErrorCode::kNotFound, kind + "/" + name, "no such plugin is registered");
  return *info;
}

void run_checks(const std::vector<Check>& checks, Failures& out) {
  for (const auto& [check, run] : checks) {
    try {
      run();
    } catch (const std::exception& e) {
      out.push_back({check, std::string("threw: ") + e.what()});
    }
  }
}

Config kit_config(const std::string& section, const std::string& name, const std::vector<std::string>& overrides) {
  Config c = Config::parse(
      "denoiser: {dim: 16, heads: 2, layers: 1, dropout: 0.0, ff_mult: 2, text_dim: 16, latent_groups: 7, "
      "latent_channels: 8}\n" +
          section + ": {type: " + name + "}\n",
      "the conformance kit's config");
  for (const std::string& o : overrides) c.apply_override(o);
  validate_experiment(c);
  return c;
}

}  // namespace effort::kit
