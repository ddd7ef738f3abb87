#include "framework/model/effort_model.h"

#include "framework/core/registry.h"

namespace effort {

std::shared_ptr<MotionVae> build_vae(const Config& config) {
  return std::shared_ptr<MotionVae>(Registry<MotionVae>::instance().create(ConfigNode(config, "vae")).release());
}

EffortModelImpl::EffortModelImpl(Config& config, const MotionVae& vae) {
  text_ = register_module("text", std::shared_ptr<TextEncoder>(
                                      Registry<TextEncoder>::instance().create(ConfigNode(config, "text")).release()));
  config.set("denoiser.text_dim", YAML::Node(text_->dim()), Source{"derived from the text encoder"});
  config.set("denoiser.latent_channels", YAML::Node(vae.latent_channels()), Source{"derived from the VAE"});
  config.set("denoiser.latent_groups", YAML::Node(vae.latent_groups()), Source{"derived from the VAE"});
  conditioning_ = std::shared_ptr<Conditioning>(
      Registry<Conditioning>::instance().create(ConfigNode(config, "conditioning")).release());
  denoiser_ = register_module("denoiser", Denoiser(config));
}

torch::Tensor EffortModelImpl::forward(const torch::Tensor& z, const torch::Tensor& t,
                                       const std::vector<std::string>& captions, const torch::Tensor& effort,
                                       const torch::Tensor& frame_pad, const torch::Tensor& guidance) {
  TextStates s = text_->encode(captions);
  if (!text_->trainable()) s.states = s.states.detach();
  return forward_encoded(z, t, s, effort, frame_pad, guidance);
}

torch::Tensor EffortModelImpl::forward_encoded(const torch::Tensor& z, const torch::Tensor& t, const TextStates& s,
                                               const torch::Tensor& effort, const torch::Tensor& frame_pad,
                                               const torch::Tensor& guidance) {
  Conditions c;
  c.guidance = guidance;
  c.text = s.states;
  c.text_pad = s.pad;
  c.effort = effort;
  c.frame_pad = frame_pad;
  return denoiser_(z, t, c);
}

}  // namespace effort
