#pragma once
// The stage-2 model: text encoder + denoiser (+ the conditioning plugin's metadata), built from an
// experiment config; and the stage-1 VAE.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/model/conditions.h"
#include "framework/model/denoiser.h"

namespace effort {

/// Builds the experiment's VAE plugin.
std::shared_ptr<MotionVae> build_vae(const Config& config);

/// Text encoder and denoiser, trained together in stage 2.
class EffortModelImpl : public torch::nn::Module {
 public:
  /// Writes the derived sizes (denoiser.text_dim, latent_channels, latent_groups) into `config`.
  EffortModelImpl(Config& config, const MotionVae& vae);
  /// v prediction for latents z [B, T', G, C] at timesteps t [B]; effort [B, G, 2] relative to the
  /// baseline; frame_pad [B, T'] (true = padding); captions already dropped where wanted;
  /// `guidance` [B] the guidance weight of each row, for a distilled student only.
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& t, const std::vector<std::string>& captions,
                        const torch::Tensor& effort, const torch::Tensor& frame_pad,
                        const torch::Tensor& guidance = {});
  /// The same with the captions already encoded (a sampler encodes them once for all its steps).
  torch::Tensor forward_encoded(const torch::Tensor& z, const torch::Tensor& t, const TextStates& text,
                                const torch::Tensor& effort, const torch::Tensor& frame_pad,
                                const torch::Tensor& guidance = {});
  TextEncoder& text() { return *text_; }
  const TextEncoder& text() const { return *text_; }
  const Conditioning& conditioning() const { return *conditioning_; }

 private:
  std::shared_ptr<TextEncoder> text_;
  std::shared_ptr<Conditioning> conditioning_;  // metadata only (captions, metric columns); not trained
  Denoiser denoiser_{nullptr};
};
TORCH_MODULE(EffortModel);

}  // namespace effort
