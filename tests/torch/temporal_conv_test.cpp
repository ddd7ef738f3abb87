// temporal_conv against LibTorch's conv1d on the same data permuted to [N, C, T]: values, the
// gradients autograd takes through it, and its hand-written VJP for many cotangents at once.
#include <gtest/gtest.h>

#include "framework/model/temporal_conv.h"

namespace effort {
namespace {

torch::Tensor by_conv1d(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b) {
  const int64_t n = x.size(0), t = x.size(1), j = x.size(2), c = x.size(3);
  auto seq = x.permute({0, 2, 3, 1}).reshape({n * j, c, t});
  return torch::conv1d(seq, w, b, 1, 1).view({n, j, w.size(0), t}).permute({0, 3, 1, 2});
}

TEST(TemporalConv, EqualsConv1dAndItsGradients) {
  torch::manual_seed(5);
  for (int64_t t : {1, 2, 9}) {
    auto x = torch::randn({2, t, 5, 4}).requires_grad_(true);
    auto w = torch::randn({6, 4, 3}).requires_grad_(true), b = torch::randn({6}).requires_grad_(true);
    auto got = temporal_conv(x, w, b);
    auto want = by_conv1d(x, w, b);
    ASSERT_EQ(got.sizes(), want.sizes()) << "T = " << t;
    EXPECT_TRUE(torch::allclose(got, want, 1e-5, 1e-5)) << "T = " << t;
    auto g = torch::randn_like(want);
    auto a = torch::autograd::grad({got}, {x, w, b}, {g});
    auto e = torch::autograd::grad({want}, {x, w, b}, {g}, /*retain_graph=*/true);
    for (size_t k = 0; k < 3; ++k)
      EXPECT_TRUE(torch::allclose(a[k], e[k], 1e-4, 1e-5)) << "T = " << t << ", input " << k;
    // The VJP by hand, three cotangents in one call, each equal to autograd's.
    auto gs = torch::randn({3, 2, t, 5, 6});
    auto v = temporal_conv_vjp(gs, w.detach());
    for (int64_t r = 0; r < 3; ++r) {
      auto ar = torch::autograd::grad({want}, {x}, {gs[r]}, /*retain_graph=*/true)[0];
      EXPECT_TRUE(torch::allclose(v[r], ar, 1e-4, 1e-5)) << "T = " << t << ", cotangent " << r;
    }
  }
}

}  // namespace
}  // namespace effort
