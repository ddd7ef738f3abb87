// The fused attention and FiLM paths against the textbook computation on the same parameters.
#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/model/attention.h"
#include "framework/model/denoiser.h"

namespace effort {
namespace {

torch::Tensor param(const torch::nn::Module& m, const std::string& name) { return m.named_parameters()[name]; }

/// softmax(q k^T / sqrt(dh)) v with separate projections, as written in the paper's references.
torch::Tensor reference_attention(const MultiHeadAttention& a, const torch::Tensor& x, const torch::Tensor& kv,
                                  int64_t heads, const torch::Tensor& pad) {
  auto lin = [&](const std::string& w, const torch::Tensor& in) {
    return torch::linear(in, param(*a, w + ".weight"), param(*a, w + ".bias"));
  };
  const int64_t n = x.size(0), lq = x.size(1), lk = kv.size(1), d = x.size(2), dh = d / heads;
  auto q = lin("wq", x).view({n, lq, heads, dh}).transpose(1, 2);
  auto k = lin("wk", kv).view({n, lk, heads, dh}).transpose(1, 2);
  auto v = lin("wv", kv).view({n, lk, heads, dh}).transpose(1, 2);
  auto s = torch::matmul(q, k.transpose(-2, -1)) / std::sqrt(static_cast<double>(dh));
  if (pad.defined()) s = s.masked_fill(pad.view({n, 1, 1, lk}), -std::numeric_limits<float>::infinity());
  auto o = torch::matmul(torch::softmax(s, -1), v).transpose(1, 2).reshape({n, lq, d});
  return lin("wo", o);
}

void expect_same_values_and_grads(MultiHeadAttention& a, const torch::Tensor& x, const torch::Tensor& kv,
                                  const torch::Tensor& pad) {
  auto fused = a(x, kv, pad);
  auto ref = reference_attention(a, x, kv, 4, pad);
  EXPECT_LT((fused - ref).abs().max().item<double>(), 1e-5);
  auto gy = torch::randn_like(fused);
  std::vector<torch::Tensor> params;
  for (auto& p : a->parameters()) params.push_back(p);
  auto g1 = torch::autograd::grad({fused}, params, {gy});
  auto g2 = torch::autograd::grad({ref}, params, {gy});
  for (size_t i = 0; i < params.size(); ++i) EXPECT_LT((g1[i] - g2[i]).abs().max().item<double>(), 1e-4) << i;
}

TEST(Attention, FusedSelfAttentionMatchesSeparateProjections) {
  torch::manual_seed(3);
  MultiHeadAttention a(32, 4);
  auto x = torch::randn({3, 9, 32});
  auto pad = torch::zeros({3, 9}, torch::kBool);
  pad[1].narrow(0, 6, 3).fill_(true);
  expect_same_values_and_grads(a, x, x, pad);
  expect_same_values_and_grads(a, x, x, {});
}

TEST(Attention, FusedCrossAttentionMatchesSeparateProjections) {
  torch::manual_seed(4);
  MultiHeadAttention a(32, 4, 16);
  auto x = torch::randn({2, 14, 32}), text = torch::randn({2, 5, 16});
  auto pad = torch::zeros({2, 5}, torch::kBool);
  pad[0].narrow(0, 3, 2).fill_(true);
  expect_same_values_and_grads(a, x, text, pad);
}

TEST(Attention, DropoutKeepsTheExpectationAndDropsTheRightShare) {
  torch::manual_seed(6);
  auto x = torch::ones({200000}, torch::requires_grad());
  auto y = masked_dropout(x, 0.25, true);
  const double dropped = (y == 0).to(torch::kFloat64).mean().item<double>();
  EXPECT_NEAR(dropped, 0.25, 0.005);
  EXPECT_NEAR(y.mean().item<double>(), 1.0, 0.01);  // kept values are 1 / 0.75
  EXPECT_NEAR(y.max().item<double>(), 1.0 / 0.75, 1e-6);
  y.sum().backward();
  EXPECT_TRUE(torch::equal(x.grad(), y.detach()));         // gradient through the same mask
  EXPECT_TRUE(masked_dropout(x, 0.25, false).is_same(x));  // identity when evaluating
  EXPECT_EQ(masked_dropout(x, 1.0, true).abs().sum().item<double>(), 0.0);
}

TEST(Attention, BlockWithAllFilmsInOneMatmulMatchesOneFilmPerSubLayer) {
  Config cfg = Config::parse(
      "denoiser: {dim: 32, heads: 4, layers: 1, dropout: 0.0, text_dim: 16}\n"
      "conditioning: {type: ema}\n");
  validate_experiment(cfg);
  torch::manual_seed(5);
  DenoiserBlock blk(cfg, 32, 0.0, false);
  blk->eval();
  {
    // FiLM starts as the identity; give it real modulation.
    torch::NoGradGuard g;
    for (auto& p : blk->named_parameters())
      if (p.key().rfind("film", 0) == 0) p.value().normal_(0, 0.3);
  }
  Conditions c;
  c.text = torch::randn({2, 5, 16});
  c.text_pad = torch::zeros({2, 5}, torch::kBool);
  c.effort = torch::rand({2, 7, 2});
  c.frame_pad = torch::zeros({2, 4}, torch::kBool);
  c.time = torch::randn({2, 32});
  auto x = torch::randn({2, 4, 7, 32});
  torch::NoGradGuard g;
  auto fused = blk(x, c);
  // The reference: each sub-layer's own Film::forward, x += FiLM_i(Sub_i(LN_i(x))).
  auto children = blk->named_children();
  auto ref = x.clone();
  for (size_t i = 0; i < blk->names().size(); ++i) {
    std::string id = std::to_string(i) + "_" + blk->names()[i];
    auto sub = std::dynamic_pointer_cast<SubLayer>(children[id]);
    auto ln = std::dynamic_pointer_cast<torch::nn::LayerNormImpl>(children["ln" + std::to_string(i)]);
    auto film = std::dynamic_pointer_cast<FilmImpl>(children["film" + std::to_string(i)]);
    ASSERT_TRUE(sub && ln && film) << id;
    ref = ref + film->forward(sub->forward(ln->forward(ref), c), c.time);
  }
  EXPECT_LT((fused - ref).abs().max().item<double>(), 1e-5);
}

}  // namespace
}  // namespace effort
