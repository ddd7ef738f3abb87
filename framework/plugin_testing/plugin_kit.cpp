#include "framework/plugin_testing/plugin_kit.h"

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <sstream>

#include "framework/core/config.h"
#include "framework/core/config_node.h"
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"
#include "framework/model/conditions.h"
#include "framework/plugin_testing/kit_checks.h"

namespace effort {
namespace {

using kit::Failures;
using kit::max_difference;
using kit::number_text;

constexpr int64_t kDim = 16, kGroups = 7, kText = 16, kTokens = 5;  // kit_config's sizes

/// The model's layers under the kit: built from one small config, with `name` in its place.
struct LayerKit {
  std::string kind, name;
  Config config;
  Schema schema;
  std::string section;  // where the plugin's own fields are read

  std::shared_ptr<SubLayer> build(uint64_t seed) const {
    torch::manual_seed(seed);
    if (kind == "conditioning")
      return std::shared_ptr<SubLayer>(Registry<Conditioning>::instance().create(ConfigNode(config, section)));
    return std::shared_ptr<SubLayer>(Registry<SubLayer>::instance().create(name, ConfigNode(config, section)));
  }
};

/// A batch of inputs: row 0's last two frames and last two text tokens are padding.
struct Inputs {
  torch::Tensor x;
  Conditions c;
  Inputs rows(int64_t from, int64_t n) const {
    Inputs r;
    r.x = x.narrow(0, from, n);
    r.c = {c.text.narrow(0, from, n), c.text_pad.narrow(0, from, n), c.effort.narrow(0, from, n),
           c.frame_pad.narrow(0, from, n), c.time.narrow(0, from, n)};
    return r;
  }
};

Inputs inputs(int64_t batch, int64_t frames, uint64_t seed) {
  torch::manual_seed(seed);
  Inputs in;
  in.x = torch::randn({batch, frames, kGroups, kDim});
  in.c.text = torch::randn({batch, kTokens, kText});
  in.c.text_pad = torch::zeros({batch, kTokens}, torch::kBool);
  in.c.text_pad[0].narrow(0, kTokens - 2, 2).fill_(true);
  in.c.effort = torch::rand({batch, kGroups, 2}) * 2;
  in.c.frame_pad = torch::zeros({batch, frames}, torch::kBool);
  if (frames >= 4) in.c.frame_pad[0].narrow(0, frames - 2, 2).fill_(true);
  in.c.time = torch::randn({batch, kDim});
  return in;
}

torch::Tensor eval_forward(SubLayer& m, const Inputs& in) {
  m.eval();
  torch::NoGradGuard no_grad;
  return m.forward(in.x, in.c);
}

void check_shapes(const LayerKit& k, SubLayer& m, Failures& out) {
  for (int64_t b : {1, 3})
    for (int64_t t : {3, 6}) {
      const Inputs in = inputs(b, t, 11);
      const torch::Tensor y = eval_forward(m, in);
      if (y.sizes() != in.x.sizes()) {
        std::ostringstream o;
        o << "input " << in.x.sizes() << " gave output " << y.sizes();
        out.push_back({"shapes", o.str()});
        return;
      }
      if (!torch::isfinite(y).all().item<bool>()) out.push_back({"shapes", "the output is not finite"});
    }
}

void check_padding(SubLayer& m, Failures& out) {
  const Inputs in = inputs(2, 6, 12);
  const torch::Tensor a = eval_forward(m, in);
  Inputs frames = in;
  frames.x = in.x.clone();
  frames.x[0].narrow(0, 4, 2).normal_().mul_(5);
  const double frame_leak = max_difference(a[0].narrow(0, 0, 4), eval_forward(m, frames)[0].narrow(0, 0, 4));
  if (frame_leak > 1e-5)
    out.push_back({"padding", "changing padded frames moved valid frames' outputs by " + number_text(frame_leak)});
  Inputs tokens = in;
  tokens.c.text = in.c.text.clone();
  tokens.c.text[0].narrow(0, kTokens - 2, 2).normal_().mul_(5);
  const double token_leak = max_difference(a[0], eval_forward(m, tokens)[0]);
  if (token_leak > 1e-5)
    out.push_back({"padding", "changing padded text tokens moved the outputs by " + number_text(token_leak)});
}

void check_rows(SubLayer& m, Failures& out) {
  const Inputs in = inputs(3, 5, 13);
  const double d = max_difference(eval_forward(m, in)[1], eval_forward(m, in.rows(1, 1))[0]);
  if (d > 1e-5)
    out.push_back(
        {"rows", "a row's output changes by " + number_text(d) +
                     " with the other rows of its batch: data-parallel ranks would not give one process's result"});
}

void check_seed(const LayerKit& k, Failures& out) {
  auto a = k.build(7), b = k.build(7);
  std::string which;
  if (!kit::same_parameters(*a, *b, &which)) {
    out.push_back({"seed", "parameter '" + which + "' differs between two constructions under one torch seed"});
    return;
  }
  const Inputs in = inputs(2, 5, 14);
  if (!torch::equal(eval_forward(*a, in), eval_forward(*b, in)))
    out.push_back({"seed", "two constructions under one torch seed give different outputs"});
}

/// Whether `name` is one of the parameters the plugin declares inert, each a name or a prefix
/// ending in '*'.
bool declared_inert(const SubLayer& m, const std::string& name) {
  for (const std::string& p : m.inert_parameters())
    if (p == name || (!p.empty() && p.back() == '*' && name.rfind(p.substr(0, p.size() - 1), 0) == 0)) return true;
  return false;
}

void check_gradients(SubLayer& m, Failures& out) {
  if (m.named_parameters().is_empty()) return;
  m.train();
  m.zero_grad();
  torch::manual_seed(15);
  const Inputs in = inputs(2, 5, 15);
  const torch::Tensor y = m.forward(in.x, in.c);
  if (!y.requires_grad()) {
    out.push_back({"gradients", "the output depends on none of its parameters"});
    m.eval();
    return;
  }
  y.square().sum().backward();
  for (const auto& p : m.named_parameters()) {
    const torch::Tensor& g = p.value().grad();
    if ((!g.defined() || g.abs().sum().item<double>() == 0) && !declared_inert(m, p.key()))
      out.push_back({"gradients", "parameter '" + p.key() + "' gets no gradient from the output"});
  }
  m.zero_grad();
  m.eval();
}

void check_save_load(const LayerKit& k, SubLayer& m, Failures& out) {
  auto fresh = k.build(99);
  if (!kit::save_into(m, *fresh, out)) return;
  const Inputs in = inputs(2, 5, 16);
  const torch::Tensor a = eval_forward(m, in), b = eval_forward(*fresh, in);
  if (!torch::equal(a, b))
    out.push_back({"save_load", "saved and loaded into a fresh instance, its output differs by " +
                                    number_text(max_difference(a, b)) + " (state it does not save?)"});
}

void check_inference(SubLayer& m, Failures& out) {
  const Inputs in = inputs(2, 5, 17);
  const torch::Tensor a = eval_forward(m, in);
  torch::Tensor b;
  {
    c10::InferenceMode guard;
    b = m.forward(in.x, in.c);
  }
  if (!torch::equal(a, b))
    out.push_back({"inference", "under inference mode the output differs by " + number_text(max_difference(a, b))});
}

void check_data_parallel(const LayerKit& k, Failures& out) {
  const Inputs in = inputs(4, 5, 18);
  kit::ParallelCase c;
  c.build = [&](uint64_t seed) -> std::shared_ptr<torch::nn::Module> { return k.build(seed); };
  const double whole = static_cast<double>(in.x.numel());
  c.loss = [&](torch::nn::Module& m, int64_t from, int64_t n) {
    const Inputs part = in.rows(from, n);
    return dynamic_cast<SubLayer&>(m).forward(part.x, part.c).square().sum() / whole;
  };
  kit::check_data_parallel(c, out);
}

LayerKit layer_kit(const std::string& kind, const std::string& name, const std::vector<std::string>& overrides) {
  LayerKit k;
  k.kind = kind;
  k.name = name;
  k.schema = kit::registered(kind, name).schema;
  k.section = kind == "conditioning" ? "conditioning" : "denoiser";
  k.config = kit::kit_config("conditioning", kind == "conditioning" ? name : "ema", overrides);
  return k;
}

}  // namespace

std::vector<std::string> kit_kinds() { return {"conditioning", "denoiser", "vae", "text", "evaluator", "dataset"}; }

std::vector<ContractFailure> check_plugin_contract(const std::string& kind, const std::string& name,
                                                   const std::vector<std::string>& overrides) {
  if (kind == "vae") return kit::check_vae(name, overrides);
  if (kind == "text") return kit::check_text(name, overrides);
  if (kind == "evaluator") return kit::check_evaluator(name, overrides);
  if (kind == "dataset") return kit::check_dataset(name, overrides);
  if (kind != "conditioning" && kind != "denoiser")
    throw Error(ErrorCode::kInvalidArgument, kind,
                "the conformance kit checks the kinds " + join(kit_kinds(), ", ") + " (not yet " + kind + ")");
  Failures out;
  LayerKit k;
  try {
    k = layer_kit(kind, name, overrides);
  } catch (const Error& e) {
    if (e.code() == ErrorCode::kNotFound) throw;
    return {{"schema", std::string("its defaults do not validate: ") + e.what()}};
  }
  kit::check_schema(k.config, k.section, k.schema, k.kind != "conditioning", out);
  std::shared_ptr<SubLayer> m;
  if (!kit::build_or_report([&] { m = k.build(1); }, out)) return out;
  if (!m->active()) return out;  // a layer with nothing to add (a metric layer under text-only conditioning)
  const std::vector<kit::Check> checks = {
      {"shapes", [&] { check_shapes(k, *m, out); }},    {"padding", [&] { check_padding(*m, out); }},
      {"rows", [&] { check_rows(*m, out); }},           {"seed", [&] { check_seed(k, out); }},
      {"gradients", [&] { check_gradients(*m, out); }}, {"save_load", [&] { check_save_load(k, *m, out); }},
      {"inference", [&] { check_inference(*m, out); }}, {"data_parallel", [&] { check_data_parallel(k, out); }},
  };
  kit::run_checks(checks, out);
  return out;
}

std::string describe(const std::string& kind, const std::string& name, const std::vector<ContractFailure>& failures) {
  std::string s;
  for (const ContractFailure& f : failures) s += kind + "/" + name + ": " + f.check + ": " + f.message + "\n";
  return s;
}

}  // namespace effort
