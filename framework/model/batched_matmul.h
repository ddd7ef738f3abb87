#pragma once
// A batched matrix product for the many small matrices of attention (7 x 7 scores per frame in
// skeletal attention, thousands of them per batch). ATen's CPU bmm makes three tensor views and a
// checked addmm per matrix when no MKL is present (Debian's build): about 135,000 view
// operations per small.yaml training step. This calls BLAS once per matrix from a parallel loop
// on raw strides, and its backward is two more of the same.
#include <torch/torch.h>

namespace effort {

/// a [..., m, k] @ b [..., k, n], the same leading (batch) sizes on both, differentiable in
/// both (and its backward in turn, under create_graph).
/// float32 CPU tensors whose matrices have one unit stride (transposed views included) run
/// without a copy, other float32 CPU layouts after one; other dtypes and devices, broadcast
/// batch sizes and sizes past BLAS's 32-bit integers go to torch::matmul.
torch::Tensor batched_matmul(const torch::Tensor& a, const torch::Tensor& b);

/// Off: every product goes to torch::matmul (ATen's bmm), so a bench can time the step both ways
/// in one run. On by default.
void set_batched_matmul_enabled(bool on);

}  // namespace effort
