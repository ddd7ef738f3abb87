// timed_layer: a layer's forward and backward times go into the phase timer, and the layer's
// result and gradients are what they are without it.
#include "framework/model/layer_phases.h"

#include <gtest/gtest.h>

#include "framework/core/phase_timer.h"

namespace effort {
namespace {

TEST(LayerPhases, TimesForwardAndBackwardWithoutChangingResultOrGradient) {
  torch::manual_seed(3);
  torch::nn::Linear lin(16, 8);
  auto x = torch::randn({4, 16}, torch::requires_grad());
  const LayerPhases p("linear");
  auto run = [&](bool timed) {
    if (x.grad().defined()) x.mutable_grad().zero_();
    auto in = x * 2;  // not a leaf: the layer's input comes from an earlier op, as in a block
    auto out =
        timed ? timed_layer(p, in, [&](const torch::Tensor& t) { return torch::tanh(lin(t)); }) : torch::tanh(lin(in));
    out.pow(2).sum().backward();
    return std::make_pair(out.detach().clone(), x.grad().clone());
  };
  phases::reset();
  phases::enable(false);
  auto plain = run(false);
  run(true);  // phases off: nothing recorded
  EXPECT_TRUE(phases::totals().empty());
  phases::enable(true);
  auto timed = run(true);
  run(true);
  phases::enable(false);
  EXPECT_TRUE(torch::equal(plain.first, timed.first));
  EXPECT_TRUE(torch::equal(plain.second, timed.second));
  auto t = phases::totals();
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].name, "linear forward");
  EXPECT_EQ(t[1].name, "linear backward");
  EXPECT_EQ(t[0].calls, 2);
  EXPECT_EQ(t[1].calls, 2);
  EXPECT_GT(t[1].seconds, 0.0);
  EXPECT_LT(t[1].seconds, 5.0);
  // Without gradients (sampling) only the forward is timed.
  phases::reset();
  phases::enable(true);
  {
    torch::NoGradGuard ng;
    timed_layer(p, x * 2, [&](const torch::Tensor& in) { return lin(in); });
  }
  phases::enable(false);
  ASSERT_EQ(phases::totals().size(), 1u);
  EXPECT_EQ(phases::totals()[0].name, "linear forward");
}

}  // namespace
}  // namespace effort
