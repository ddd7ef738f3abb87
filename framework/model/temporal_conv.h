#pragma once
// A stride-1 convolution along time with kernel 3 and padding 1 on channels-last tensors
// [..., T, J, C] (the skeleton VAE's layout), as one GEMM against the three taps side by side and
// two shifted adds. LibTorch's conv1d on the same data, permuted to [N, C, T], ran at about 22
// GFLOP/s on 2 cores for the VAE's shapes (a loop over 300 short sequences); one GEMM runs near
// the matmul peak and needs no permutes.
#include <torch/torch.h>

namespace effort {

/// What the frame before the first and the frame after the last are: zeros (conv1d's padding),
/// or the edge frame repeated (a motion held still beyond its ends, rather than a jump to zero).
enum class TemporalPadding { kZeros, kReplicate };

/// x [B, T, J, I], weight [O, I, 3] (conv1d's layout), bias [O] or undefined -> [B, T, J, O]:
/// conv1d's cross-correlation, y[t] = sum_s x[t + s - 1] weight[:, :, s]. Differentiable.
torch::Tensor temporal_conv(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                            TemporalPadding padding = TemporalPadding::kZeros);

/// The gradient at x for cotangents g [..., T, J, O] of temporal_conv's output (any leading
/// dimensions, so that many cotangents go back in one GEMM).
torch::Tensor temporal_conv_vjp(const torch::Tensor& g, const torch::Tensor& weight,
                                TemporalPadding padding = TemporalPadding::kZeros);

}  // namespace effort
