#pragma once
// What the conformance kit's kinds share (plugin_kit.cpp holds the layers' checks, vae_kit.cpp
// the autoencoders').
#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "framework/core/config.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/plugin_testing/plugin_kit.h"

namespace effort::kit {

using Failures = std::vector<ContractFailure>;

std::string number_text(double v);
double max_difference(const torch::Tensor& a, const torch::Tensor& b);

/// Every field of `schema` documented, and a value out of each field's range or choices an error
/// naming it when `config`'s `section` is validated (`open`: the section has other keys too).
void check_schema(const Config& config, const std::string& section, const Schema& schema, bool open, Failures& out);

/// Whether two modules have the same parameters, by name and value; the first that differs in `which`.
bool same_parameters(torch::nn::Module& a, torch::nn::Module& b, std::string* which);

/// Two constructions by `build` under one torch seed have the same parameters (the `seed` check).
void check_seed(const std::function<std::shared_ptr<torch::nn::Module>(uint64_t seed)>& build, Failures& out);

/// The module's state saved and loaded into `fresh`; false (and a failure) if loading failed.
bool save_into(torch::nn::Module& m, torch::nn::Module& fresh, Failures& out);

/// The config the kit builds plugins from: a small denoiser, `section: {type: name}` for the kind
/// checked (other plugin sections at their defaults), then `overrides`, validated.
Config kit_config(const std::string& section, const std::string& name, const std::vector<std::string>& overrides = {});

/// The captions the kit fits text encoders and evaluators on.
const std::vector<std::string>& kit_captions();

/// Runs `build`; false, with a failure, when it throws: `needs` for a config error (a setting no
/// default can give, such as a weights file: reported as such, not as broken), `build` otherwise.
bool build_or_report(const std::function<void()>& build, Failures& out);

/// A fresh folder under the system's temporary one, removed with this object.
struct ScratchDir {
  explicit ScratchDir(const std::string& what);
  ~ScratchDir();
  std::string path;
};

/// The registered plugin `name` of `kind` (kNotFound otherwise).
const PluginInfo& registered(const std::string& kind, const std::string& name);

/// A named check; run_checks runs each, a check that throws failing with what it threw.
using Check = std::pair<const char*, std::function<void()>>;
void run_checks(const std::vector<Check>& checks, Failures& out);

/// What the data-parallel check trains: a module built under a torch seed, and its loss on rows
/// [from, from + n) of one fixed batch of `rows`, as its share of the whole batch's loss (the
/// shares of the ranks sum to the whole batch's).
struct ParallelCase {
  std::function<std::shared_ptr<torch::nn::Module>(uint64_t seed)> build;
  std::function<torch::Tensor(torch::nn::Module&, int64_t from, int64_t n)> loss;
  int64_t rows = 4;
};

/// One step on 2 Gloo ranks (the rows split between them) gives one process's gradients on
/// every rank, in eval mode (kit_data_parallel.cpp).
void check_data_parallel(const ParallelCase& c, Failures& out);

/// The VAE checks (vae_kit.cpp), the text encoders' (text_kit.cpp) and the evaluators'; `overrides` (KEY=VALUE)
/// change the config the plugin is built from.
Failures check_vae(const std::string& name, const std::vector<std::string>& overrides);
Failures check_text(const std::string& name, const std::vector<std::string>& overrides);
Failures check_evaluator(const std::string& name, const std::vector<std::string>& overrides);  // evaluator_kit.cpp
Failures check_dataset(const std::string& name, const std::vector<std::string>& overrides);    // dataset_kit.cpp

}  // namespace effort::kit
