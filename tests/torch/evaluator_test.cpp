// The text-motion evaluator plugin: a motion's embedding does not depend on its batch, the
// InfoNCE loss treats shared captions as neither positives nor negatives, and its vocabulary
// round-trips.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/text_motion_evaluator.h"
#include "tests/test_support.h"

namespace effort {
namespace {

std::unique_ptr<TextMotionEvaluator> tiny(double temperature = 0.1) {
  Config c = Config::parse(
      "evaluator: {type: contrastive_gru, hidden: 16, word_dim: 8, embed: 6, dropout: 0.0, temperature: " +
      std::to_string(temperature) + "}\n");
  validate_experiment(c);
  return Registry<TextMotionEvaluator>::instance().create(ConfigNode(c, "evaluator"));
}

TEST(Evaluator, IsRegisteredAndEmbedsUnitVectorsIndependentOfTheBatch) {
  ASSERT_NE(registries::find("evaluator"), nullptr);
  EXPECT_NE(registries::find("evaluator")->find("contrastive_gru"), nullptr);
  torch::manual_seed(3);
  auto ev = tiny();
  ev->eval();
  torch::NoGradGuard ng;
  auto a = torch::randn({1, 40, 263}), b = torch::randn({1, 24, 263});
  auto alone_a = ev->embed_motion(a, {40}), alone_b = ev->embed_motion(b, {24});
  // b padded to 40 frames with zeros (the mean in normalised space), batched with a.
  auto both = ev->embed_motion(torch::cat({a, torch::cat({b, torch::zeros({1, 16, 263})}, 1)}), {40, 24});
  EXPECT_LT((both[0] - alone_a[0]).abs().max().item<double>(), 1e-5);
  EXPECT_LT((both[1] - alone_b[0]).abs().max().item<double>(), 1e-5);
  EXPECT_NEAR(alone_a.norm().item<double>(), 1.0, 1e-5);
  // What lies past a motion's length does not reach it.
  auto noisy = ev->embed_motion(torch::cat({a, torch::cat({b, torch::randn({1, 16, 263})}, 1)}), {40, 24});
  EXPECT_LT((noisy[1] - alone_b[0]).abs().max().item<double>(), 1e-5);
  auto t = ev->embed_text({"a person walks forward.", "", "zzz unknown words"});
  EXPECT_EQ(t.size(0), 3);
  EXPECT_NEAR(t[1].norm().item<double>(), 1.0, 1e-5);
  EXPECT_THROW(ev->embed_motion(a, {42}), Error);
  EXPECT_THROW(ev->embed_motion(a, {40, 40}), Error);
}

TEST(Evaluator, InfoNceLeavesSharedCaptionsOut) {
  auto ev = tiny(0.5);
  // Two rows, orthogonal motions; text 0 matches motion 0 exactly, text 1 matches motion 1.
  auto m = torch::tensor({{1.0f, 0.0f}, {0.0f, 1.0f}}), t = m.clone();
  auto none = torch::zeros({2, 2}, torch::kBool);
  // Each direction: -log(e^2 / (e^2 + e^0)) with logits cos / 0.5.
  const double want = -std::log(std::exp(2.0) / (std::exp(2.0) + 1.0));
  EXPECT_NEAR(ev->loss(m, t, none).item<double>(), want, 1e-6);
  // The rows share a caption: neither is the other's negative, and the loss is 0.
  auto shared = torch::ones({2, 2}, torch::kBool);
  EXPECT_NEAR(ev->loss(m, t, shared).item<double>(), 0.0, 1e-6);
}

TEST(Evaluator, VocabularyRoundTripsAndABadOneIsNamed) {
  test::TempDir d;
  auto ev = tiny();
  ev->fit({"a person walks forward.", "a person waves."});
  ev->save_extra(d.path());
  auto back = tiny();
  back->load_extra(d.path());
  torch::manual_seed(1);
  auto ea = ev->embed_text({"a person waves."});
  // Same words, same ids: with the same weights the embeddings agree.
  torch::NoGradGuard ng;
  for (size_t i = 0; i < ev->parameters().size(); ++i) back->parameters()[i].copy_(ev->parameters()[i]);
  EXPECT_LT((back->embed_text({"a person waves."}) - ea).abs().max().item<double>(), 1e-6);
  test::write_text(d / "evaluator_vocab.txt", "walks\nperson\n");
  EXPECT_THROW(back->load_extra(d.path()), Error);
  test::TempDir empty;
  EXPECT_THROW(back->load_extra(empty.path()), Error);
}

}  // namespace
}  // namespace effort
