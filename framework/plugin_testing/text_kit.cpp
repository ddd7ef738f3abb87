// The conformance kit's checks of a text encoder (kind "text"): schema, shapes, padding (a
// caption's states do not depend on the longer captions batched with it), seed, gradients (a
// trainable encoder's parameters all learn, a frozen one's none), save/load with its extra files
// (the vocabulary), inference, unknown words, and data-parallel.

#include "framework/core/config_node.h"
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/model/conditions.h"
#include "framework/plugin_testing/kit_checks.h"

namespace effort::kit {
namespace {

// What the encoder is asked to encode besides the captions it is fitted on (kit_captions); the last
// word of the probes is never in those.
const std::vector<std::string> kProbes = {"a person waves", "someone walks forward and kicks with the left leg",
                                          "a person jumps zyzzyva"};

struct TextKit {
  Config config;
  std::shared_ptr<TextEncoder> build(uint64_t seed) const {
    torch::manual_seed(seed);
    std::shared_ptr<TextEncoder> t(Registry<TextEncoder>::instance().create(ConfigNode(config, "text")));
    t->fit(kit_captions());
    return t;
  }
};

TextStates eval_encode(TextEncoder& t, const std::vector<std::string>& captions) {
  t.eval();
  torch::NoGradGuard no_grad;
  return t.encode(captions);
}

/// The valid token states of row `row`, [valid, D].
torch::Tensor valid_states(const TextStates& s, int64_t row) { return s.states[row].index({s.pad[row].logical_not()}); }

void check_shapes(TextEncoder& t, Failures& out) {
  const TextStates s = eval_encode(t, kProbes);
  const int64_t b = static_cast<int64_t>(kProbes.size());
  if (s.states.dim() != 3 || s.states.size(0) != b || s.states.size(2) != t.dim() || s.pad.dim() != 2 ||
      s.pad.size(0) != b || s.pad.size(1) != s.states.size(1) || s.pad.scalar_type() != torch::kBool) {
    std::ostringstream o;
    o << b << " captions gave states " << s.states.sizes() << " and a mask " << s.pad.sizes() << " of "
      << s.pad.scalar_type() << " (want [" << b << ", L, dim() = " << t.dim() << "] and bool [" << b << ", L])";
    out.push_back({"shapes", o.str()});
    return;
  }
  for (int64_t i = 0; i < b; ++i)
    if (s.pad[i].logical_not().sum().item<int64_t>() == 0)
      out.push_back({"shapes", "caption '" + kProbes[static_cast<size_t>(i)] + "' has no valid token"});
  if (!torch::isfinite(s.states).all().item<bool>()) out.push_back({"shapes", "the token states are not finite"});
}

void check_padding(TextEncoder& t, Failures& out) {
  const TextStates together = eval_encode(t, kProbes), alone = eval_encode(t, {kProbes[0]});
  const torch::Tensor a = valid_states(together, 0), b = valid_states(alone, 0);
  if (a.sizes() != b.sizes()) {
    out.push_back({"padding", "a caption has " + std::to_string(a.size(0)) +
                                  " valid tokens batched with longer ones but " + std::to_string(b.size(0)) +
                                  " alone"});
    return;
  }
  const double d = max_difference(a, b);
  if (d > 1e-5)
    out.push_back({"padding", "a caption's valid token states change by " + number_text(d) +
                                  " when longer captions share its batch (padding or other rows leak in)"});
}

void check_gradients(TextEncoder& t, Failures& out) {
  if (!t.trainable()) {
    for (const auto& p : t.named_parameters())
      if (p.value().requires_grad())
        out.push_back({"gradients", "a frozen encoder (trainable() false) has parameter '" + p.key() +
                                        "' that requires a gradient"});
    return;
  }
  t.train();
  t.zero_grad();
  torch::manual_seed(31);
  const TextStates s = t.encode(kit_captions());
  if (!s.states.requires_grad()) {
    out.push_back({"gradients", "trainable() is true but the states depend on none of its parameters"});
    t.eval();
    return;
  }
  (s.states * s.pad.logical_not().unsqueeze(-1)).square().sum().backward();
  for (const auto& p : t.named_parameters()) {
    const torch::Tensor& g = p.value().grad();
    if (p.value().requires_grad() && (!g.defined() || g.abs().sum().item<double>() == 0))
      out.push_back({"gradients", "parameter '" + p.key() + "' gets no gradient from the valid token states"});
  }
  t.zero_grad();
  t.eval();
}

void check_save_load(const TextKit& k, TextEncoder& t, Failures& out) {
  ScratchDir dir("text");
  t.save_extra(dir.path);
  torch::manual_seed(99);
  // A fresh instance that has seen none of the training captions: what it knows comes from the files.
  std::shared_ptr<TextEncoder> fresh(Registry<TextEncoder>::instance().create(ConfigNode(k.config, "text")));
  if (!save_into(t, *fresh, out)) return;
  try {
    fresh->load_extra(dir.path);
  } catch (const std::exception& e) {
    out.push_back({"save_load", std::string("loading the extra files it saved failed: ") + e.what()});
    return;
  }
  const TextStates a = eval_encode(t, kProbes), b = eval_encode(*fresh, kProbes);
  if (!torch::equal(a.pad, b.pad) || !torch::equal(a.states, b.states))
    out.push_back({"save_load",
                   "saved (weights and extra files) and loaded into a fresh instance, its states differ"
                   " (a vocabulary or other state it does not save?)"});
  else if (fresh->vocabulary() != t.vocabulary())
    out.push_back({"save_load", "saved and loaded, its vocabulary differs"});
}

void check_inference(TextEncoder& t, Failures& out) {
  const TextStates a = eval_encode(t, kProbes);
  TextStates b;
  {
    c10::InferenceMode guard;
    b = t.encode(kProbes);
  }
  if (!torch::equal(a.states, b.states) || !torch::equal(a.pad, b.pad))
    out.push_back(
        {"inference", "under inference mode the states differ by " + number_text(max_difference(a.states, b.states))});
}

void check_unknown_words(TextEncoder& t, Failures& out) {
  if (t.vocabulary().empty()) return;  // an open vocabulary reads any word
  const std::vector<std::string> unknown = t.unknown_words(kProbes[2]);
  if (std::find(unknown.begin(), unknown.end(), "zyzzyva") == unknown.end())
    out.push_back({"unknown_words", "a word it was never fitted on ('zyzzyva') is not named by unknown_words()"});
  if (!t.unknown_words(kit_captions()[0]).empty())
    out.push_back({"unknown_words", "unknown_words() names words of the captions it was fitted on"});
}

void check_data_parallel(const TextKit& k, Failures& out) {
  ParallelCase c;
  c.build = [&](uint64_t seed) -> std::shared_ptr<torch::nn::Module> { return k.build(seed); };
  c.loss = [&](torch::nn::Module& m, int64_t from, int64_t n) {
    const std::vector<std::string> rows(kit_captions().begin() + from, kit_captions().begin() + from + n);
    const TextStates s = dynamic_cast<TextEncoder&>(m).encode(rows);
    return (s.states * s.pad.logical_not().unsqueeze(-1)).square().sum() / static_cast<double>(kit_captions().size());
  };
  c.rows = static_cast<int64_t>(kit_captions().size());
  kit::check_data_parallel(c, out);
}

}  // namespace

Failures check_text(const std::string& name, const std::vector<std::string>& overrides) {
  const PluginInfo& info = registered("text", name);
  TextKit k;
  try {
    k.config = kit_config("text", name, overrides);
  } catch (const Error& e) {
    return {{"schema", std::string("its defaults do not validate: ") + e.what()}};
  }
  Failures out;
  check_schema(k.config, "text", info.schema, false, out);
  std::shared_ptr<TextEncoder> t;
  if (!build_or_report([&] { t = k.build(1); }, out)) return out;
  const std::vector<Check> checks = {
      {"shapes", [&] { check_shapes(*t, out); }},
      {"padding", [&] { check_padding(*t, out); }},
      {"seed",
       [&] { check_seed([&](uint64_t seed) -> std::shared_ptr<torch::nn::Module> { return k.build(seed); }, out); }},
      {"gradients", [&] { check_gradients(*t, out); }},
      {"save_load", [&] { check_save_load(k, *t, out); }},
      {"inference", [&] { check_inference(*t, out); }},
      {"unknown_words", [&] { check_unknown_words(*t, out); }},
      {"data_parallel", [&] { check_data_parallel(k, out); }},  // a frozen encoder has nothing to check
  };
  run_checks(checks, out);
  return out;
}

}  // namespace effort::kit
