// MotionVae's default decoder linearisation: one decode with its autograd graph kept, and one
// backward pass through it per cotangent (the graph retained between them). Decoding R copies
// for a single backward pass measured slower on the skeleton VAE (README, issue 23).
#include "framework/model/conditions.h"

namespace effort {

DecoderLinearisation MotionVae::linearise_decoder(const torch::Tensor& latents) {
  torch::AutoGradMode grad(true);
  auto z = latents.detach().requires_grad_(true);
  auto y = decode(z);
  DecoderLinearisation out;
  out.output = y.detach();
  out.vjp = [z, y](const torch::Tensor& g) {
    torch::AutoGradMode on(true);
    std::vector<torch::Tensor> rows;
    for (int64_t r = 0; r < g.size(0); ++r)
      rows.push_back(torch::autograd::grad({y}, {z}, {g[r]}, /*retain_graph=*/true)[0]);
    return torch::stack(rows);
  };
  return out;
}

}  // namespace effort
