#include "framework/model/layer_phases.h"

#include <memory>

#include "framework/core/phase_timer.h"

namespace effort {

torch::Tensor timed_layer(const LayerPhases& p, const torch::Tensor& input,
                          const std::function<torch::Tensor(const torch::Tensor&)>& layer) {
  if (!phases::enabled()) return layer(input);
  torch::Tensor out;
  {
    phases::Scope forward(p.forward.c_str());
    out = layer(input);
  }
  if (!out.requires_grad() || !input.requires_grad() || input.is_leaf()) return out;
  // A hook on the output runs when its gradient arrives; one on the input (a pre-hook of the
  // node that made it) when every use inside the layer has added to its gradient.
  auto started = std::make_shared<double>(0);
  out.register_hook([started](const torch::Tensor&) { *started = phases::now_seconds(); });
  const std::string name = p.backward;
  input.register_hook([started, name](const torch::Tensor&) {
    if (*started > 0) phases::add(name, phases::now_seconds() - *started);
  });
  return out;
}

}  // namespace effort
