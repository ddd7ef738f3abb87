// MotionVae's default decoder linearisation: autograd through the decoder, all cotangents in one
// backward pass over that many copies of the latents.
#include "framework/model/conditions.h"

namespace effort {

DecoderLinearisation MotionVae::linearise_decoder(const torch::Tensor& latents) {
  DecoderLinearisation out;
  {
    torch::NoGradGuard ng;
    out.output = decode(latents);
  }
  const torch::Tensor z = latents.detach();
  out.vjp = [this, z](const torch::Tensor& g) {
    torch::AutoGradMode grad(true);
    const int64_t r = g.size(0);
    std::vector<int64_t> shape{r};
    for (int64_t d : z.sizes()) shape.push_back(d);
    auto copies = z.unsqueeze(0).expand(shape).reshape({r * z.size(0), z.size(1), z.size(2), z.size(3)});
    copies = copies.contiguous().requires_grad_(true);
    auto y = decode(copies);
    return torch::autograd::grad({y}, {copies}, {g.reshape(y.sizes())})[0].view(shape);
  };
  return out;
}

}  // namespace effort
