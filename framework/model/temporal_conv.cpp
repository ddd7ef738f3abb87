#include "framework/model/temporal_conv.h"

namespace effort {
namespace {

// a [..., T, J, C] shifted by one frame toward later (the first frame zero) or earlier (the last
// frame zero): the taps' contributions from the frame before and the frame after.
torch::Tensor from_frame_before(const torch::Tensor& a) {
  const int64_t t = a.size(-3);
  return torch::constant_pad_nd(a.narrow(-3, 0, t - 1), {0, 0, 0, 0, 1, 0});
}
torch::Tensor from_frame_after(const torch::Tensor& a) {
  const int64_t t = a.size(-3);
  return torch::constant_pad_nd(a.narrow(-3, 1, t - 1), {0, 0, 0, 0, 0, 1});
}

}  // namespace

torch::Tensor temporal_conv(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  const int64_t o = weight.size(0);
  // [I, 3 * O]: column s * O + k holds weight[k, :, s].
  auto taps = weight.permute({1, 2, 0}).reshape({weight.size(1), 3 * o});
  auto y = torch::matmul(x, taps);
  auto out = y.narrow(-1, o, o) + from_frame_before(y.narrow(-1, 0, o)) + from_frame_after(y.narrow(-1, 2 * o, o));
  return bias.defined() ? out + bias : out;
}

torch::Tensor temporal_conv_vjp(const torch::Tensor& g, const torch::Tensor& weight) {
  const int64_t i = weight.size(1);
  // [O, 3 * I]: column s * I + c holds weight[:, c, s]. Input frame u fed output u + 1 through
  // tap 0, u through tap 1 and u - 1 through tap 2.
  auto taps = weight.permute({0, 2, 1}).reshape({weight.size(0), 3 * i});
  auto y = torch::matmul(g, taps);
  return y.narrow(-1, i, i) + from_frame_after(y.narrow(-1, 0, i)) + from_frame_before(y.narrow(-1, 2 * i, i));
}

}  // namespace effort
