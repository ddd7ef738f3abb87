// batched_matmul against torch::matmul: values and both gradients, on the layouts attention
// hands it (permuted heads, transposed keys) and on the ones it must copy or pass on.
#include <gtest/gtest.h>

#include "framework/model/batched_matmul.h"

namespace effort {
namespace {

void expect_same_as_matmul(const torch::Tensor& a0, const torch::Tensor& b0) {
  auto a = a0.detach().requires_grad_(true), b = b0.detach().requires_grad_(true);
  auto ra = a0.detach().clone().requires_grad_(true), rb = b0.detach().clone().requires_grad_(true);
  auto got = batched_matmul(a, b), want = torch::matmul(ra, rb);
  ASSERT_EQ(got.sizes(), want.sizes());
  EXPECT_TRUE(torch::allclose(got, want, 1e-5, 1e-5));
  auto g = torch::randn_like(want);
  (got * g).sum().backward();
  (want * g).sum().backward();
  EXPECT_TRUE(torch::allclose(a.grad(), ra.grad(), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(b.grad(), rb.grad(), 1e-5, 1e-5));
}

TEST(BatchedMatmul, EqualsMatmulOnAttentionsLayouts) {
  torch::manual_seed(3);
  // Skeletal attention's scores: q and k are heads of one projection, [N, H, 7, dh] views whose
  // batch dimensions do not collapse into one stride, and k is transposed.
  auto qkv = torch::randn({12, 7, 3, 4, 8}).permute({2, 0, 3, 1, 4}).unbind(0);
  expect_same_as_matmul(qkv[0], qkv[1].transpose(-2, -1));
  // The weights times v: a contiguous [N, H, 7, 7] against a view.
  expect_same_as_matmul(torch::randn({12, 4, 7, 7}), qkv[2]);
  // Plain 3-D batches, transposed on either side, and single rows and columns.
  expect_same_as_matmul(torch::randn({5, 6, 3}).transpose(1, 2), torch::randn({5, 4, 6}).transpose(1, 2));
  expect_same_as_matmul(torch::randn({5, 1, 3}), torch::randn({5, 3, 1}));
  // Larger matrices (BLAS's own size), as they are and transposed on both sides.
  expect_same_as_matmul(torch::randn({3, 20, 30}), torch::randn({3, 30, 20}));
  expect_same_as_matmul(torch::randn({3, 30, 20}).transpose(1, 2), torch::randn({3, 20, 30}).transpose(1, 2));
  // Enough matrices that the parallel loop hands them to the worker threads.
  expect_same_as_matmul(torch::randn({4096, 7, 16}), torch::randn({4096, 16, 7}));
  // A size-1 dimension whose stride is not what a contiguous tensor's would be.
  expect_same_as_matmul(torch::randn({5, 3, 1}).transpose(1, 2), torch::randn({5, 3, 4}));
  // A strided view with no unit stride is copied first.
  expect_same_as_matmul(torch::randn({4, 6, 10}).slice(2, 0, 10, 2), torch::randn({4, 5, 3}));
}

TEST(BatchedMatmul, PassesWhatItDoesNotHandleToMatmul) {
  torch::manual_seed(4);
  auto a = torch::randn({3, 4, 5}, torch::kDouble), b = torch::randn({3, 5, 2}, torch::kDouble);
  EXPECT_TRUE(torch::allclose(batched_matmul(a, b), torch::matmul(a, b)));
  // A batch that broadcasts.
  auto c = torch::randn({1, 4, 5}), d = torch::randn({3, 5, 2});
  EXPECT_TRUE(torch::allclose(batched_matmul(c, d), torch::matmul(c, d)));
  // Empty inner dimension: zeros, as matmul gives.
  auto e = batched_matmul(torch::randn({2, 3, 0}), torch::randn({2, 0, 4}));
  EXPECT_TRUE(torch::equal(e, torch::zeros({2, 3, 4})));
}

TEST(BatchedMatmul, ItsBackwardIsDifferentiableToo) {
  torch::manual_seed(5);
  auto a = torch::randn({3, 4, 5}).requires_grad_(true), b = torch::randn({3, 5, 2}).requires_grad_(true);
  auto ra = a.detach().clone().requires_grad_(true), rb = b.detach().clone().requires_grad_(true);
  auto second = [](const torch::Tensor& y, const torch::Tensor& x, const torch::Tensor& other) {
    auto g = torch::autograd::grad({y.pow(2).sum()}, {x}, {}, /*retain_graph=*/true, /*create_graph=*/true)[0];
    return torch::autograd::grad({g.sum()}, {other})[0];
  };
  auto got = second(batched_matmul(a, b), a, b), want = second(torch::matmul(ra, rb), ra, rb);
  EXPECT_TRUE(torch::allclose(got, want, 1e-4, 1e-5));
}

}  // namespace
}  // namespace effort
