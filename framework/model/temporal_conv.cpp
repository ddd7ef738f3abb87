#include "framework/model/temporal_conv.h"

namespace effort {
namespace {

// a [..., T, J, C] shifted by one frame toward later (frame t gets frame t - 1's) or earlier
// (frame t gets frame t + 1's): the taps' contributions from the frame before and the frame
// after. The frame shifted in at the edge is zero, or with kReplicate the edge frame again.
torch::Tensor from_frame_before(const torch::Tensor& a, TemporalPadding p) {
  const int64_t t = a.size(-3);
  if (p == TemporalPadding::kReplicate) return torch::cat({a.narrow(-3, 0, 1), a.narrow(-3, 0, t - 1)}, -3);
  return torch::constant_pad_nd(a.narrow(-3, 0, t - 1), {0, 0, 0, 0, 1, 0});
}
torch::Tensor from_frame_after(const torch::Tensor& a, TemporalPadding p) {
  const int64_t t = a.size(-3);
  if (p == TemporalPadding::kReplicate) return torch::cat({a.narrow(-3, 1, t - 1), a.narrow(-3, t - 1, 1)}, -3);
  return torch::constant_pad_nd(a.narrow(-3, 1, t - 1), {0, 0, 0, 0, 0, 1});
}

// The transposes of the two shifts: where a shift read a frame, its gradient goes back to it. A
// replicated edge frame was read twice (as itself and as the padding), so it gets both.
torch::Tensor to_frame_before(const torch::Tensor& g, TemporalPadding p) {  // transpose of from_frame_before
  const int64_t t = g.size(-3);
  auto out = from_frame_after(g, TemporalPadding::kZeros);
  if (p != TemporalPadding::kReplicate) return out;
  if (t == 1) return g;
  return torch::cat({out.narrow(-3, 0, 1) + g.narrow(-3, 0, 1), out.narrow(-3, 1, t - 1)}, -3);
}
torch::Tensor to_frame_after(const torch::Tensor& g, TemporalPadding p) {  // transpose of from_frame_after
  const int64_t t = g.size(-3);
  auto out = from_frame_before(g, TemporalPadding::kZeros);
  if (p != TemporalPadding::kReplicate) return out;
  if (t == 1) return g;
  return torch::cat({out.narrow(-3, 0, t - 1), out.narrow(-3, t - 1, 1) + g.narrow(-3, t - 1, 1)}, -3);
}

}  // namespace

torch::Tensor temporal_conv(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                            TemporalPadding padding) {
  const int64_t o = weight.size(0);
  // [I, 3 * O]: column s * O + k holds weight[k, :, s].
  auto taps = weight.permute({1, 2, 0}).reshape({weight.size(1), 3 * o});
  auto y = torch::matmul(x, taps);
  auto out = y.narrow(-1, o, o) + from_frame_before(y.narrow(-1, 0, o), padding) +
             from_frame_after(y.narrow(-1, 2 * o, o), padding);
  return bias.defined() ? out + bias : out;
}

torch::Tensor temporal_conv_vjp(const torch::Tensor& g, const torch::Tensor& weight, TemporalPadding padding) {
  const int64_t i = weight.size(1);
  // [O, 3 * I]: column s * I + c holds weight[:, c, s]. Tap 0 read each output's frame before,
  // tap 2 its frame after.
  auto taps = weight.permute({0, 2, 1}).reshape({weight.size(0), 3 * i});
  auto y = torch::matmul(g, taps);
  return y.narrow(-1, i, i) + to_frame_before(y.narrow(-1, 0, i), padding) +
         to_frame_after(y.narrow(-1, 2 * i, i), padding);
}

}  // namespace effort
