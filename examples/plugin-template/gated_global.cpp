// A conditioning module (kind "conditioning"): the global effort embedding, every region's metrics
// in one token, with a learned gate per latent group on what it adds, so that training can turn
// the effort input down where a body part does not need it. With one token there is nothing to
// attend over (a softmax over one key is 1, and its query and key would never learn): the token
// is projected and added to every latent token of a group, times the group's gate.
#include <torch/torch.h>

#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/conditions.h"

namespace effort_template {

using effort::ConfigNode;
using effort::Schema;

class GatedGlobalEmbedding : public effort::Conditioning {
 public:
  static Schema schema() {
    return Schema().number("gate_init", 0.0, -10, 10, "each latent group's gate logit at the start (0: half open)");
  }
  explicit GatedGlobalEmbedding(const ConfigNode& n) {
    // The denoiser's width and latent groups are its section's (set from the VAE).
    const ConfigNode denoiser(n.config(), "denoiser");
    const int64_t d = denoiser.get_int("dim"), g = denoiser.get_int("latent_groups");
    embed_ = register_module("embed", torch::nn::Linear(2 * g, d));
    norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    out_ = register_module("out", torch::nn::Linear(d, d));
    gate_ = register_parameter("gate", torch::full({1, 1, g, 1}, n.get_double("gate_init")));
  }
  torch::Tensor forward(const torch::Tensor& x, const effort::Conditions& c) override {
    const int64_t b = x.size(0), t = x.size(1), g = x.size(2), d = x.size(3);
    const auto token = out_(norm_(embed_(c.effort.reshape({b, -1})))).view({b, 1, 1, d});
    return (token * torch::sigmoid(gate_)).expand({b, t, g, d}).contiguous();
  }
  std::vector<int64_t> metric_columns() const override { return {0, 1}; }

 private:
  torch::nn::Linear embed_{nullptr};
  torch::nn::LayerNorm norm_{nullptr};
  torch::nn::Linear out_{nullptr};
  torch::Tensor gate_;
};

}  // namespace effort_template

EFFORT_REGISTER(effort::Conditioning, "gated_global", effort_template::GatedGlobalEmbedding,
                "the template's conditioning: one global effort token, gated per latent group");
