#pragma once
// The latent denoiser: input MLP, positional encoding over the T'·G tokens, L blocks stacked as a
// skip transformer, output MLP. A block runs its sub-layers (plugins named in YAML) in order,
// each as x += FiLM_t(Dropout(Sub(LN(x)))).
#include <torch/torch.h>

#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/model/conditions.h"
#include "framework/model/layer_phases.h"

namespace effort {

/// Feature-wise linear modulation by the timestep embedding: h * (1 + scale) + shift.
class FilmImpl : public torch::nn::Module {
 public:
  explicit FilmImpl(int64_t dim);
  torch::Tensor forward(const torch::Tensor& h, const torch::Tensor& time);  // h [B, ..., D], time [B, D]
  const torch::nn::Linear& proj() const { return proj_; }

 private:
  torch::nn::Linear proj_{nullptr};
};
TORCH_MODULE(Film);

/// One block: its sub-layers, each with its LayerNorm and FiLM.
class DenoiserBlockImpl : public torch::nn::Module {
 public:
  DenoiserBlockImpl(const Config& config, int64_t dim, double dropout, bool skip_input);
  torch::Tensor forward(torch::Tensor x, const Conditions& c, const torch::Tensor& skip = {});
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
  std::vector<LayerPhases> phases_;  // one per sub-layer, for the training profile
  std::vector<std::shared_ptr<SubLayer>> subs_;
  std::vector<torch::nn::LayerNorm> norms_;
  std::vector<Film> films_;
  torch::nn::Linear skip_proj_{nullptr};
  double dropout_;
};
TORCH_MODULE(DenoiserBlock);

/// The skip-transformer denoiser predicting v from z_t [B, T', G, C].
class DenoiserImpl : public torch::nn::Module {
 public:
  explicit DenoiserImpl(const Config& config);
  /// `c.time` is filled here from `t` (and `c.guidance` where the denoiser takes the weight).
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& t, Conditions c);
  int64_t dim() const { return dim_; }

 private:
  int64_t dim_, channels_, groups_;
  torch::nn::Sequential in_{nullptr}, time_mlp_{nullptr}, out_{nullptr};
  torch::nn::Sequential guidance_mlp_{nullptr};  // denoiser.guidance_input: a distilled student's
  torch::nn::LayerNorm out_norm_{nullptr};
  torch::Tensor group_embedding_;
  std::vector<DenoiserBlock> in_blocks_, out_blocks_;
  DenoiserBlock middle_{nullptr};
};
TORCH_MODULE(Denoiser);

/// The `denoiser:` section schema (registered as an experiment section).
Schema denoiser_schema();

}  // namespace effort
