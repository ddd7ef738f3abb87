// A denoiser sub-layer (kind "denoiser", named in `denoiser.block`): a position-wise MLP whose
// update is scaled per channel by a learned gate that starts closed, so a block begins as the
// identity and opens the layer as it learns.
#include <torch/torch.h>

#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/conditions.h"

namespace effort_template {

class GatedFeedForward : public effort::SubLayer {
 public:
  static effort::Schema schema() { return effort::Schema(); }
  explicit GatedFeedForward(const effort::ConfigNode& n) {
    const int64_t d = n.get_int("dim"), h = d * n.get_int("ff_mult");
    net_ = register_module("net",
                           torch::nn::Sequential(torch::nn::Linear(d, h), torch::nn::GELU(), torch::nn::Linear(h, d)));
    gate_ = register_parameter("gate", torch::zeros({d}));
  }
  torch::Tensor forward(const torch::Tensor& x, const effort::Conditions&) override {
    return net_->forward(x) * torch::tanh(gate_ + 0.1);
  }

 private:
  torch::nn::Sequential net_{nullptr};
  torch::Tensor gate_;
};

}  // namespace effort_template

EFFORT_REGISTER(effort::SubLayer, "gated_feed_forward", effort_template::GatedFeedForward,
                "the template's sub-layer: an MLP behind a learned per-channel gate");
