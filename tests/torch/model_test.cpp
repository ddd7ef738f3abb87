// Model plugins: shapes, masking and gradients on small sizes.
#include <gtest/gtest.h>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/conditions.h"
#include "framework/model/effort_model.h"
#include "tests/test_support.h"

namespace effort {
namespace {

Config small_config(const std::string& conditioning = "ema", const std::string& metrics = "[peak, collective]") {
  Config c = Config::parse(
      "denoiser: {dim: 32, heads: 4, layers: 3, dropout: 0.0}\n"
      "text: {type: learned, dim: 16, layers: 1, heads: 2, vocab_size: 64}\n"
      "vae: {type: skeleton_vae, channels: 16, latent: 8}\n"
      "conditioning: {type: " +
      conditioning + (conditioning == "ema" || conditioning == "global_embedding" ? ", metrics: " + metrics : "") +
      "}\n");
  validate_experiment(c);
  return c;
}

TEST(ModelPlugins, AllExpectedPluginsAreRegistered) {
  const std::map<std::string, std::vector<std::string>> expected = {
      {"conditioning", {"ema", "global_embedding", "none", "adverb_text"}},
      {"denoiser",
       {"temporal_attention", "skeletal_attention", "metric_attention", "text_cross_attention", "feed_forward"}},
      {"vae", {"skeleton_vae"}},
      {"text", {"learned"}},
      {"evaluator", {"contrastive_gru"}},
  };
  for (const auto& [kind, names] : expected) {
    RegistryBase* r = registries::find(kind);
    ASSERT_NE(r, nullptr) << kind;
    for (const auto& n : names) EXPECT_NE(r->find(n), nullptr) << kind << "/" << n;
  }
}

// Shapes, padding, gradients, saving: the conformance kit (plugin_kit_test.cpp). Here: its loss
// parts and the shapes it refuses.
TEST(SkeletonVae, LossPartsAndRefusedShapes) {
  Config c = small_config();
  auto vae = build_vae(c);
  torch::manual_seed(0);
  auto f = torch::randn({2, 16, 263});
  auto enc = vae->encode(f);
  EXPECT_EQ(enc.mean.sizes(), (std::vector<int64_t>{2, 4, 7, 8}));
  EXPECT_EQ(vae->decode(enc.mean).sizes(), (std::vector<int64_t>{2, 16, 263}));
  auto mask = torch::ones({2, 16}, torch::kBool);
  mask[1].narrow(0, 8, 8).fill_(false);
  std::map<std::string, double> parts;
  auto loss = vae->loss(f, mask, &parts);
  EXPECT_TRUE(std::isfinite(loss.item<double>()));
  EXPECT_GT(parts["recon"], 0);
  EXPECT_GT(parts["kl"], 0);
  EXPECT_THROW(vae->encode(torch::randn({1, 18, 263})), Error);
  EXPECT_THROW(vae->encode(torch::randn({1, 16, 262})), Error);
}

// The displacement term: the L1 of the frame-to-frame change of the root-relative positions (the
// 63 ric features), decoded against given, over frame pairs inside each row's length only, added
// to the loss at its weight. In eval mode the latents are the encoder's mean, so the decoded
// motion can be recomputed here.
TEST(SkeletonVae, DisplacementTermIsTheL1OfTheFrameToFrameChangeOverValidPairs) {
  auto build = [](double weight, const std::string& padding) {
    Config c = Config::parse("vae: {type: skeleton_vae, channels: 16, latent: 8, temporal_padding: " + padding +
                             ", displacement_weight: " + std::to_string(weight) + "}\n");
    validate_experiment(c);
    torch::manual_seed(3);
    auto vae = build_vae(c);
    vae->eval();
    return vae;
  };
  for (const std::string padding : {"zeros", "replicate"}) {
    auto with = build(2.0, padding), without = build(0.0, padding);
    torch::manual_seed(1);
    auto f = torch::randn({2, 16, 263});
    auto mask = torch::ones({2, 16}, torch::kBool);
    mask[1].narrow(0, 12, 4).fill_(false);  // row 1: 12 frames, 11 pairs
    std::map<std::string, double> parts, parts0;
    const double loss = with->loss(f, mask, &parts).item<double>();
    const double loss0 = without->loss(f, mask, &parts0).item<double>();
    EXPECT_EQ(parts0.count("displacement"), 0u);
    torch::NoGradGuard ng;
    auto rec = with->decode(with->encode(f).mean);
    double sum = 0;
    for (int64_t b = 0; b < 2; ++b) {
      const int64_t frames = b == 0 ? 16 : 12;
      auto ric = [&](const torch::Tensor& x) { return x[b].narrow(0, 0, frames).narrow(1, 4, 63); };
      auto step = [](const torch::Tensor& p) { return p.narrow(0, 1, p.size(0) - 1) - p.narrow(0, 0, p.size(0) - 1); };
      sum += (step(ric(rec)) - step(ric(f))).abs().sum().item<double>();
    }
    const double want = sum / ((15 + 11) * 63.0);
    EXPECT_NEAR(parts["displacement"], want, 1e-5 * want) << padding;
    EXPECT_NEAR(loss - loss0, 2.0 * want, 1e-4 * want) << padding;
  }
}

// The new options' bad values are the config's errors, naming the field.
TEST(SkeletonVae, BadPaddingAndDisplacementWeightAreConfigErrors) {
  for (const char* bad : {"temporal_padding: mirror", "displacement_weight: -1", "displacement_weight: 101"}) {
    Config c = Config::parse(std::string("vae: {type: skeleton_vae, ") + bad + "}\n");
    try {
      validate_experiment(c);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(bad).substr(0, std::string(bad).find(':'))), std::string::npos)
          << e.what();
    }
  }
}

TEST(SkeletonVae, ParameterCountIsSmall) {
  Config c = Config::parse("vae: {type: skeleton_vae}\n");
  validate_experiment(c);
  auto vae = build_vae(c);
  int64_t n = 0;
  for (const auto& p : vae->parameters()) n += p.numel();
  EXPECT_LT(n, 400000);
  EXPECT_GT(n, 20000);
}

struct Fixture {
  Config cfg;
  std::shared_ptr<MotionVae> vae;
  EffortModel model{nullptr};
  explicit Fixture(const std::string& cond = "ema", const std::string& metrics = "[peak, collective]")
      : cfg(small_config(cond, metrics)) {
    vae = build_vae(cfg);
    model = EffortModel(cfg, *vae);
    model->text().fit({"a person walks forward", "a person waves their left hand"});
    model->eval();
  }
};

TEST(EffortModel, DenoiserShapesAndGradientsReachEma) {
  Fixture fx;
  fx.model->train();
  torch::manual_seed(1);
  auto z = torch::randn({2, 5, 7, 8});
  auto v = fx.model->forward(z, torch::tensor({3, 900}), {"a person walks forward", ""}, torch::rand({2, 7, 2}),
                             torch::zeros({2, 5}, torch::kBool));
  EXPECT_EQ(v.sizes(), z.sizes());
  v.pow(2).mean().backward();
  bool ema_grad = false, text_grad = false;
  for (const auto& p : fx.model->named_parameters()) {
    if (p.key().find("region_identity") != std::string::npos && p.value().grad().defined())
      ema_grad = ema_grad || p.value().grad().abs().sum().item<double>() > 0;
    if (p.key().find("text.embed") != std::string::npos && p.value().grad().defined())
      text_grad = text_grad || p.value().grad().abs().sum().item<double>() > 0;
  }
  EXPECT_TRUE(ema_grad);
  EXPECT_TRUE(text_grad);
}

TEST(EffortModel, PaddedFramesDoNotLeakIntoValidOnes) {
  Fixture fx;
  torch::NoGradGuard g;
  auto z = torch::randn({1, 6, 7, 8});
  auto pad = torch::zeros({1, 6}, torch::kBool);
  pad[0].narrow(0, 4, 2).fill_(true);
  auto e = torch::rand({1, 7, 2});
  auto a = fx.model->forward(z, torch::tensor({500}), {"a person walks forward"}, e, pad);
  auto z2 = z.clone();
  z2[0].narrow(0, 4, 2).normal_();
  auto b = fx.model->forward(z2, torch::tensor({500}), {"a person walks forward"}, e, pad);
  EXPECT_LT((a.narrow(1, 0, 4) - b.narrow(1, 0, 4)).abs().max().item<double>(), 1e-5);
  EXPECT_GT((a.narrow(1, 4, 2) - b.narrow(1, 4, 2)).abs().max().item<double>(), 1e-4);
}

double effort_sensitivity(Fixture& fx, int column) {
  torch::NoGradGuard g;
  torch::manual_seed(3);
  auto z = torch::randn({1, 4, 7, 8});
  auto e = torch::ones({1, 7, 2});
  auto a =
      fx.model->forward(z, torch::tensor({100}), {"a person walks forward"}, e, torch::zeros({1, 4}, torch::kBool));
  auto e2 = e.clone();
  e2.select(2, column).fill_(2.0);
  auto b =
      fx.model->forward(z, torch::tensor({100}), {"a person walks forward"}, e2, torch::zeros({1, 4}, torch::kBool));
  return (a - b).abs().max().item<double>();
}

TEST(Conditioning, EffortReachesTheOutputOnlyWhereConfigured) {
  Fixture ema;
  // Give the FiLM layers (zero at init) some weight so the metric layer's output shows.
  for (auto& p : ema.model->named_parameters())
    if (p.key().find("film") != std::string::npos) p.value().data().normal_(0, 0.1);
  EXPECT_GT(effort_sensitivity(ema, 0), 1e-6);
  EXPECT_GT(effort_sensitivity(ema, 1), 1e-6);
  Fixture peak("ema", "[peak]");
  for (auto& p : peak.model->named_parameters())
    if (p.key().find("film") != std::string::npos) p.value().data().normal_(0, 0.1);
  EXPECT_GT(effort_sensitivity(peak, 0), 1e-6);
  EXPECT_EQ(effort_sensitivity(peak, 1), 0.0);
  Fixture global("global_embedding");
  for (auto& p : global.model->named_parameters())
    if (p.key().find("film") != std::string::npos) p.value().data().normal_(0, 0.1);
  EXPECT_GT(effort_sensitivity(global, 1), 1e-6);
  Fixture none("none");
  EXPECT_EQ(effort_sensitivity(none, 0), 0.0);
  for (const auto& p : none.model->named_parameters())
    EXPECT_EQ(p.key().find("metric_attention"), std::string::npos) << p.key();
}

/// An EMA conditioning with `field_value` fails validation with an error naming `field`.
void expect_conditioning_refused(const std::string& field_value, const std::string& field) {
  Config bad =
      Config::parse("denoiser: {dim: 32, heads: 4}\nconditioning: {type: ema, " + field_value + "}\n", "bad.yaml");
  try {
    validate_experiment(bad);
    ADD_FAILURE() << field_value << " was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(Conditioning, OwnRegionScopeKeepsARegionsRequestInItsLatentGroup) {
  // Region 3's effort is changed: with scope own_region only latent group 3's update moves
  // (exactly), with the paper's scope every group's does.
  auto update_change = [](const std::string& scope) {
    Config c = Config::parse(
        "denoiser: {dim: 32, heads: 4, layers: 3, dropout: 0.0}\n"
        "text: {type: learned, dim: 16, layers: 1, heads: 2, vocab_size: 64}\n"
        "vae: {type: skeleton_vae, channels: 16, latent: 8}\n"
        "conditioning: {type: ema, scope: " +
            scope + ", attn_dropout: 0.0}\n",
        "own.yaml");
    validate_experiment(c);
    torch::manual_seed(3);
    auto cond = Registry<Conditioning>::instance().create(ConfigNode(c, "conditioning"));
    cond->eval();
    Conditions a;
    a.effort = torch::ones({2, 7, 2});
    auto x = torch::randn({2, 5, 7, 32});
    auto base = cond->forward(x, a);
    EXPECT_EQ(base.sizes(), x.sizes());
    Conditions b = a;
    b.effort = a.effort.clone();
    b.effort.index_put_({torch::indexing::Slice(), 3}, 1.8);
    return (cond->forward(x, b) - base).abs().amax({0, 1, 3});  // [7]: the largest change per group
  };
  auto own = update_change("own_region");
  for (int g = 0; g < 7; ++g) {
    if (g == 3)
      EXPECT_GT(own[g].item<double>(), 1e-4);
    else
      EXPECT_EQ(own[g].item<double>(), 0.0) << "group " << g;
  }
  auto all = update_change("all");
  for (int g = 0; g < 7; ++g) EXPECT_GT(all[g].item<double>(), 1e-6) << "group " << g;
  expect_conditioning_refused("scope: nearby", "scope");
}

TEST(Conditioning, TokenDropoutHidesSingleRegionsOnlyInTraining) {
  // With scope own_region a row's latent group 3 reads only region 3's token: changing region
  // 3's effort moves that row's group 3 unless its token was dropped. The same draws (one seed)
  // serve both forward passes, so a row's token is dropped in both or in neither.
  Config c = Config::parse(
      "denoiser: {dim: 32, heads: 4, layers: 3, dropout: 0.0}\n"
      "text: {type: learned, dim: 16, layers: 1, heads: 2, vocab_size: 64}\n"
      "vae: {type: skeleton_vae, channels: 16, latent: 8}\n"
      "conditioning: {type: ema, scope: own_region, attn_dropout: 0.0, token_dropout: 0.75}\n",
      "drop.yaml");
  validate_experiment(c);
  torch::manual_seed(5);
  auto cond = Registry<Conditioning>::instance().create(ConfigNode(c, "conditioning"));
  EXPECT_TRUE(cond->named_parameters().contains("unspecified"));
  const int64_t rows = 200;
  auto x = torch::randn({rows, 3, 7, 32});
  Conditions a, b;
  a.effort = torch::ones({rows, 7, 2});
  b.effort = a.effort.clone();
  b.effort.index_put_({torch::indexing::Slice(), 3}, 1.8);
  auto moved_rows = [&] {
    torch::manual_seed(11);
    auto ya = cond->forward(x, a);
    torch::manual_seed(11);
    auto yb = cond->forward(x, b);
    return ((yb - ya).select(2, 3).abs().amax({1, 2}) > 1e-6).sum().item<int64_t>();
  };
  cond->train();
  const int64_t moved = moved_rows();
  // Binomial(200, 0.25): mean 50, sd 6.1; the bounds are 4 sd either side.
  EXPECT_GT(moved, 25);
  EXPECT_LT(moved, 75);
  cond->eval();
  EXPECT_EQ(moved_rows(), rows);
  // Without dropout the module has no such parameter, so runs trained before it keep loading.
  Config plain = Config::parse(
      "denoiser: {dim: 32, heads: 4}\nvae: {type: skeleton_vae, channels: 16, latent: 8}\nconditioning: {type: ema}\n");
  validate_experiment(plain);
  EXPECT_FALSE(Registry<Conditioning>::instance()
                   .create(ConfigNode(plain, "conditioning"))
                   ->named_parameters()
                   .contains("unspecified"));
  expect_conditioning_refused("token_dropout: 1.5", "token_dropout");
}

TEST(Conditioning, AdverbBaselineWritesSpeedAdverbs) {
  Fixture fx("adverb_text");
  const Conditioning& c = fx.model->conditioning();
  EXPECT_FALSE(c.uses_effort());
  EXPECT_EQ(c.caption("a person runs forward.", 0.7), "a person runs forward extremely slowly.");
  EXPECT_EQ(c.caption("a person runs forward.", 0.9), "a person runs forward slowly.");
  EXPECT_EQ(c.caption("a person runs forward.", 1.0), "a person runs forward.");
  EXPECT_EQ(c.caption("a person runs forward.", 1.2), "a person runs forward very fast.");
  EXPECT_EQ(c.caption("a person runs forward.", 3.0), "a person runs forward extremely fast.");
}

TEST(EffortModel, ConfigErrorsNameTheField) {
  Config c = Config::parse("denoiser: {dim: 30, heads: 4}\nconditioning: {type: emaa}\n", "m.yaml");
  try {
    validate_experiment(c);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'ema'?"), std::string::npos) << e.what();
  }
  Config bad = small_config();
  bad.set("denoiser.dim", YAML::Node(30), Source{"test"});
  auto vae = build_vae(bad);
  EXPECT_THROW(EffortModel(bad, *vae), Error);  // 30 is not a multiple of 4 heads
}

}  // namespace
}  // namespace effort

namespace effort {
namespace {

// A prompt's words outside the training captions' vocabulary are named (each once, in order,
// as the user typed them lower-cased), and the vocabulary survives the run directory.
TEST(LearnedTextEncoder, NamesTheWordsItDoesNotKnowAndKeepsItsVocabulary) {
  Config c = small_config();
  auto text = Registry<TextEncoder>::instance().create(ConfigNode(c, "text"));
  text->fit({"a person walks", "a person walks happily", "someone kicks"});
  // Most frequent first, ties by spelling; no special tokens.
  EXPECT_EQ(text->vocabulary(), (std::vector<std::string>{"a", "person", "walks", "happily", "kicks", "someone"}));
  EXPECT_EQ(text->unknown_words("A man walks, jogs and JOGS across the room."),
            (std::vector<std::string>{"man", "jogs", "and", "across", "the", "room"}));
  EXPECT_TRUE(text->unknown_words("Someone kicks happily").empty());
  EXPECT_TRUE(text->unknown_words("").empty());

  test::TempDir d;
  const std::string dir = d.path();
  text->save_extra(dir);
  auto loaded = Registry<TextEncoder>::instance().create(ConfigNode(c, "text"));
  loaded->load_extra(dir);
  EXPECT_EQ(loaded->vocabulary(), text->vocabulary());
  EXPECT_EQ(loaded->unknown_words("a man walks"), std::vector<std::string>{"man"});
}

}  // namespace
}  // namespace effort

namespace effort {
namespace {

// With stemming, punch / punches / punching are one token, and a prompt's inflections of known
// words are not unknown; the words named are still the ones the user typed.
TEST(LearnedTextEncoder, StemmingSharesATokenBetweenInflections) {
  Config c = Config::parse(
      "denoiser: {dim: 32, heads: 4, layers: 3, dropout: 0.0}\n"
      "text: {type: learned, dim: 16, layers: 1, heads: 2, vocab_size: 64, stem: true}\n"
      "vae: {type: skeleton_vae, channels: 16, latent: 8}\n"
      "conditioning: {type: ema}\n");
  validate_experiment(c);
  auto text = Registry<TextEncoder>::instance().create(ConfigNode(c, "text"));
  text->fit({"a person punches", "someone punching angrily", "a person punches", "a person punch"});
  // One token for the three, shown as the captions' most frequent spelling of it.
  const std::vector<std::string> vocab = text->vocabulary();
  EXPECT_EQ(std::count(vocab.begin(), vocab.end(), "punches"), 1) << vocab.size();
  EXPECT_EQ(std::count(vocab.begin(), vocab.end(), "punch") + std::count(vocab.begin(), vocab.end(), "punching"), 0);
  EXPECT_EQ(std::count(vocab.begin(), vocab.end(), "angrily"), 1);  // "angrili" is the token
  EXPECT_TRUE(text->unknown_words("a person punches").empty());
  // Saved and loaded: the same tokens and the same words shown.
  test::TempDir d;
  text->save_extra(d.path());
  const std::string saved = read_file(d / "vocab.txt");
  EXPECT_NE(saved.find("punch\tpunches\n"), std::string::npos) << saved;
  auto loaded = Registry<TextEncoder>::instance().create(ConfigNode(c, "text"));
  loaded->load_extra(d.path());
  EXPECT_EQ(loaded->vocabulary(), vocab);
  EXPECT_TRUE(loaded->unknown_words("A person punched angrily").empty());
  for (const auto& w : vocab) EXPECT_TRUE(loaded->unknown_words(w).empty()) << w;
  // A damaged line shows its token: an empty word, or one that does not read back to it.
  test::write_text(d / "vocab.txt", "<pad>\n<start>\n<unk>\npunch\t\nperson\tkicks\n");
  loaded->load_extra(d.path());
  EXPECT_EQ(loaded->vocabulary(), (std::vector<std::string>{"punch", "person"}));
  EXPECT_EQ(text->unknown_words("a man punches wildly"), (std::vector<std::string>{"man", "wildly"}));
  // The same encoding for inflections: the token ids match, so do the states.
  torch::manual_seed(0);
  text->eval();
  auto a = text->encode({"a person punches"}), b = text->encode({"a person punching"});
  EXPECT_TRUE(torch::equal(a.states, b.states));
  // Without stemming they are different words.
  Config plain = small_config();
  auto unstemmed = Registry<TextEncoder>::instance().create(ConfigNode(plain, "text"));
  unstemmed->fit({"a person punches"});
  EXPECT_EQ(unstemmed->unknown_words("a person punching"), std::vector<std::string>{"punching"});
}

}  // namespace
}  // namespace effort
