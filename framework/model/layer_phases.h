#pragma once
// Per-layer forward and backward times for the training profile (issue 23), recorded into the
// phase timer (framework/core/phase_timer.h) only while it is enabled.
#include <torch/torch.h>

#include <functional>
#include <string>

namespace effort {

/// A layer's two phase names, kept for the layer's lifetime (phases hold them by pointer).
struct LayerPhases {
  explicit LayerPhases(const std::string& layer) : forward(layer + " forward"), backward(layer + " backward") {}
  std::string forward, backward;
};

/// `layer(input)`, its forward pass timed into `p.forward` and, when the result is
/// differentiated, its backward pass (from the gradient reaching the output to the gradient of
/// `input` being complete) into `p.backward`. While phases are off it is `layer(input)` alone.
torch::Tensor timed_layer(const LayerPhases& p, const torch::Tensor& input,
                          const std::function<torch::Tensor(const torch::Tensor&)>& layer);

}  // namespace effort
