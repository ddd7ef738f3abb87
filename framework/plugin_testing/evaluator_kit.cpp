// The conformance kit's checks of a text-motion evaluator (kind "evaluator"): schema, shapes (one
// embedding space for motions and captions), rows (a motion's embedding alone and batched with
// longer, padded motions; a caption's likewise), seed, gradients from its contrastive loss,
// save/load with its extra files, inference. No data-parallel check: an evaluator trains in one
// process, its contrastive loss coupling every row of a batch.
#include <sstream>

#include "framework/core/config_node.h"
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/model/text_motion_evaluator.h"
#include "framework/plugin_testing/kit_checks.h"

namespace effort::kit {
namespace {

constexpr int64_t kFeatures = 263;

struct EvaluatorKit {
  Config config;
  std::shared_ptr<TextMotionEvaluator> create(uint64_t seed) const {
    torch::manual_seed(seed);
    return std::shared_ptr<TextMotionEvaluator>(
        Registry<TextMotionEvaluator>::instance().create(ConfigNode(config, "evaluator")));
  }
  std::shared_ptr<TextMotionEvaluator> build(uint64_t seed) const {
    auto e = create(seed);
    e->fit(kit_captions());
    return e;
  }
};

/// Motions of 2, 4 and 3 frame multiples (row 0 the shortest, padded with noise past its length).
struct Motions {
  torch::Tensor features;
  std::vector<int> lengths;
};

Motions motions(const TextMotionEvaluator& e, uint64_t seed) {
  const int m = e.frame_multiple();
  torch::manual_seed(seed);
  return {torch::randn({3, 4 * m, kFeatures}), {2 * m, 4 * m, 3 * m}};
}

std::pair<torch::Tensor, torch::Tensor> eval_embed(TextMotionEvaluator& e, const Motions& m,
                                                   const std::vector<std::string>& captions) {
  e.eval();
  torch::NoGradGuard no_grad;
  return {e.embed_motion(m.features, m.lengths), e.embed_text(captions)};
}

void check_shapes(TextMotionEvaluator& e, Failures& out) {
  if (e.frame_multiple() < 1) {
    out.push_back({"shapes", "frame_multiple() is " + std::to_string(e.frame_multiple())});
    return;
  }
  const Motions m = motions(e, 41);
  const auto [mo, te] = eval_embed(e, m, kit_captions());
  const int64_t b = m.features.size(0), c = static_cast<int64_t>(kit_captions().size());
  if (mo.dim() != 2 || mo.size(0) != b || te.dim() != 2 || te.size(0) != c || mo.size(1) != te.size(1)) {
    std::ostringstream o;
    o << b << " motions gave " << mo.sizes() << " and " << c << " captions " << te.sizes()
      << " (want [B, E] both, one E)";
    out.push_back({"shapes", o.str()});
    return;
  }
  if (!torch::isfinite(mo).all().item<bool>() || !torch::isfinite(te).all().item<bool>())
    out.push_back({"shapes", "the embeddings are not finite"});
}

void check_rows(TextMotionEvaluator& e, Failures& out) {
  const Motions m = motions(e, 42);
  const std::vector<std::string>& captions = kit_captions();
  const auto [mo, te] = eval_embed(e, m, captions);
  Motions alone{m.features.narrow(0, 0, 1).narrow(1, 0, m.lengths[0]), {m.lengths[0]}};
  const auto [mo1, te1] = eval_embed(e, alone, {captions[0]});
  const double dm = max_difference(mo[0], mo1[0]), dt = max_difference(te[0], te1[0]);
  if (dm > 1e-5)
    out.push_back({"rows", "a motion's embedding changes by " + number_text(dm) +
                               " batched with longer motions (the padding past its length or other rows leak in)"});
  if (dt > 1e-5)
    out.push_back({"rows", "a caption's embedding changes by " + number_text(dt) + " batched with longer captions"});
}

void check_gradients(TextMotionEvaluator& e, Failures& out) {
  e.train();
  e.zero_grad();
  torch::manual_seed(43);
  Motions m = motions(e, 43);
  const std::vector<std::string> captions(kit_captions().begin(), kit_captions().begin() + 3);
  e.loss(e.embed_motion(m.features, m.lengths), e.embed_text(captions), torch::zeros({3, 3}, torch::kBool)).backward();
  for (const auto& p : e.named_parameters()) {
    const torch::Tensor& g = p.value().grad();
    if (p.value().requires_grad() && (!g.defined() || g.abs().sum().item<double>() == 0))
      out.push_back({"gradients", "parameter '" + p.key() + "' gets no gradient from the loss"});
  }
  e.zero_grad();
  e.eval();
}

void check_save_load(const EvaluatorKit& k, TextMotionEvaluator& e, Failures& out) {
  ScratchDir dir("evaluator");
  e.save_extra(dir.path);
  auto fresh = k.create(99);  // never fitted: what it knows comes from the files
  if (!save_into(e, *fresh, out)) return;
  try {
    fresh->load_extra(dir.path);
  } catch (const std::exception& ex) {
    out.push_back({"save_load", std::string("loading the extra files it saved failed: ") + ex.what()});
    return;
  }
  const Motions m = motions(e, 44);
  const auto a = eval_embed(e, m, kit_captions()), b = eval_embed(*fresh, m, kit_captions());
  if (!torch::equal(a.first, b.first) || !torch::equal(a.second, b.second))
    out.push_back({"save_load",
                   "saved (weights and extra files) and loaded into a fresh instance, its embeddings "
                   "differ (a vocabulary or other state it does not save?)"});
}

void check_inference(TextMotionEvaluator& e, Failures& out) {
  const Motions m = motions(e, 45);
  const auto a = eval_embed(e, m, kit_captions());
  c10::InferenceMode guard;
  if (!torch::equal(a.first, e.embed_motion(m.features, m.lengths)) ||
      !torch::equal(a.second, e.embed_text(kit_captions())))
    out.push_back({"inference", "under inference mode its embeddings differ"});
}

}  // namespace

Failures check_evaluator(const std::string& name, const std::vector<std::string>& overrides) {
  const PluginInfo& info = registered("evaluator", name);
  EvaluatorKit k;
  try {
    k.config = kit_config("evaluator", name, overrides);
  } catch (const Error& e) {
    return {{"schema", std::string("its defaults do not validate: ") + e.what()}};
  }
  Failures out;
  check_schema(k.config, "evaluator", info.schema, false, out);
  std::shared_ptr<TextMotionEvaluator> e;
  if (!build_or_report([&] { e = k.build(1); }, out)) return out;
  const std::vector<Check> checks = {
      {"shapes", [&] { check_shapes(*e, out); }},
      {"rows", [&] { check_rows(*e, out); }},
      {"seed",
       [&] { check_seed([&](uint64_t seed) -> std::shared_ptr<torch::nn::Module> { return k.build(seed); }, out); }},
      {"gradients", [&] { check_gradients(*e, out); }},
      {"save_load", [&] { check_save_load(k, *e, out); }},
      {"inference", [&] { check_inference(*e, out); }},
  };
  run_checks(checks, out);
  return out;
}

}  // namespace effort::kit
