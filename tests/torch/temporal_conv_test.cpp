// temporal_conv against LibTorch's conv1d on the same data permuted to [N, C, T]: values, the
// gradients autograd takes through it, and its hand-written VJP for many cotangents at once, with
// zero and with replicated edges.
#include <gtest/gtest.h>

#include "framework/model/temporal_conv.h"

namespace effort {
namespace {

torch::Tensor by_conv1d(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b,
                        TemporalPadding p = TemporalPadding::kZeros) {
  const int64_t n = x.size(0), t = x.size(1), j = x.size(2), c = x.size(3);
  auto seq = x.permute({0, 2, 3, 1}).reshape({n * j, c, t});
  if (p == TemporalPadding::kReplicate) {
    // conv1d on the sequence with its edge frames repeated once, unpadded.
    seq = torch::cat({seq.narrow(2, 0, 1), seq, seq.narrow(2, t - 1, 1)}, 2);
    return torch::conv1d(seq, w, b, std::vector<int64_t>{1}, std::vector<int64_t>{0})
        .view({n, j, w.size(0), t})
        .permute({0, 3, 1, 2});
  }
  return torch::conv1d(seq, w, b, 1, 1).view({n, j, w.size(0), t}).permute({0, 3, 1, 2});
}

void expect_equal_to_conv1d(TemporalPadding p) {
  torch::manual_seed(5);
  for (int64_t t : {1, 2, 3, 9}) {
    auto x = torch::randn({2, t, 5, 4}).requires_grad_(true);
    auto w = torch::randn({6, 4, 3}).requires_grad_(true), b = torch::randn({6}).requires_grad_(true);
    auto got = temporal_conv(x, w, b, p);
    auto want = by_conv1d(x, w, b, p);
    ASSERT_EQ(got.sizes(), want.sizes()) << "T = " << t;
    EXPECT_TRUE(torch::allclose(got, want, 1e-5, 1e-5)) << "T = " << t;
    auto g = torch::randn_like(want);
    auto a = torch::autograd::grad({got}, {x, w, b}, {g});
    auto e = torch::autograd::grad({want}, {x, w, b}, {g}, /*retain_graph=*/true);
    for (size_t k = 0; k < 3; ++k)
      EXPECT_TRUE(torch::allclose(a[k], e[k], 1e-4, 1e-5)) << "T = " << t << ", input " << k;
    // The VJP by hand, three cotangents in one call, each equal to autograd's.
    auto gs = torch::randn({3, 2, t, 5, 6});
    auto v = temporal_conv_vjp(gs, w.detach(), p);
    for (int64_t r = 0; r < 3; ++r) {
      auto ar = torch::autograd::grad({want}, {x}, {gs[r]}, /*retain_graph=*/true)[0];
      EXPECT_TRUE(torch::allclose(v[r], ar, 1e-4, 1e-5)) << "T = " << t << ", cotangent " << r;
    }
  }
}

TEST(TemporalConv, EqualsConv1dAndItsGradients) { expect_equal_to_conv1d(TemporalPadding::kZeros); }

// The edge frames repeated: conv1d on a sequence padded by hand with copies of its first and
// last frames (T = 1 and 2, where one frame is both edges, included).
TEST(TemporalConv, WithReplicatedEdgesEqualsConv1dOnTheEdgesRepeated) {
  expect_equal_to_conv1d(TemporalPadding::kReplicate);
}

}  // namespace
}  // namespace effort
