#include "framework/model/denoiser.h"

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/attention.h"

namespace effort {

Schema denoiser_schema() {
  Schema s;
  s.integer("dim", 256, 8, 4096, "token width D")
      .integer("heads", 8, 1, 64, "attention heads")
      .integer("layers", 5, 1, 64, "blocks L (skip-transformer: L/2 in, middle if odd, L/2 out)")
      .number("dropout", 0.1, 0, 0.9, "dropout on each sub-layer's output")
      .integer("ff_mult", 4, 1, 16, "feed-forward hidden width = ff_mult * D")
      .integer("text_dim", 0, 0, 100000, "set from the text encoder; leave 0")
      .integer("latent_channels", 32, 1, 1024, "set from the VAE; leave as is")
      .integer("latent_groups", 7, 1, 64, "set from the VAE; leave as is")
      .boolean("guidance_input", false,
               "take the classifier-free guidance weight as an input, embedded beside the timestep (a few-step "
               "student distilled by `effort distill`, which sets it)");
  Field block{"block", FieldType::kList, "sub-layers of every block, in order (denoiser plugins)"};
  block.element = FieldType::kString;
  block.default_value = YAML::Node(std::vector<std::string>{
      "temporal_attention", "skeletal_attention", "metric_attention", "text_cross_attention", "feed_forward"});
  block.min_items = 1;
  s.add(block);
  return s;
}

namespace {
Field denoiser_section() {
  Field f{"denoiser", FieldType::kMap, "the latent denoiser"};
  f.sub = std::make_shared<Schema>(denoiser_schema());
  return f;
}
}  // namespace
EFFORT_EXPERIMENT_SECTION(denoiser_section());

FilmImpl::FilmImpl(int64_t dim) {
  proj_ = register_module("proj", torch::nn::Linear(dim, 2 * dim));
  // Start as the identity modulation.
  torch::NoGradGuard g;
  proj_->weight.zero_();
  proj_->bias.zero_();
}

torch::Tensor FilmImpl::forward(const torch::Tensor& h, const torch::Tensor& time) {
  auto ss = proj_(torch::silu(time));  // [B, 2D]
  std::vector<int64_t> shape(h.dim(), 1);
  shape[0] = h.size(0);
  shape.back() = h.size(-1);
  auto scale = ss.narrow(1, 0, h.size(-1)).view(shape), shift = ss.narrow(1, h.size(-1), h.size(-1)).view(shape);
  return h * (1 + scale) + shift;
}

DenoiserBlockImpl::DenoiserBlockImpl(const Config& config, int64_t dim, double dropout, bool skip_input)
    : dropout_(dropout) {
  auto names = config.at("denoiser.block").as<std::vector<std::string>>();
  auto& reg = Registry<SubLayer>::instance();
  ConfigNode node(config, "denoiser");
  for (size_t i = 0; i < names.size(); ++i) {
    reg.get(names[i], config.where("denoiser.block." + std::to_string(i)));
    std::shared_ptr<SubLayer> sub(reg.create(names[i], node).release());
    if (!sub->active()) continue;  // a metric layer under text-only conditioning
    std::string id = std::to_string(i) + "_" + names[i];
    names_.push_back(names[i]);
    phases_.emplace_back("denoiser " + names[i]);
    subs_.push_back(register_module(id, sub));
    norms_.push_back(
        register_module("ln" + std::to_string(i), torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim}))));
    films_.push_back(register_module("film" + std::to_string(i), Film(dim)));
  }
  if (skip_input) skip_proj_ = register_module("skip", torch::nn::Linear(2 * dim, dim));
}

torch::Tensor DenoiserBlockImpl::forward(torch::Tensor x, const Conditions& c, const torch::Tensor& skip) {
  if (skip_proj_) x = skip_proj_(torch::cat({x, skip}, -1));
  // Every sub-layer's FiLM reads the same timestep embedding: one matmul for all of them.
  std::vector<torch::Tensor> ws, bs;
  for (const auto& f : films_) {
    ws.push_back(f->proj()->weight);
    bs.push_back(f->proj()->bias);
  }
  const int64_t d = x.size(-1);
  auto ss = torch::linear(torch::silu(c.time), torch::cat(ws), torch::cat(bs));  // [B, 2D * subs]
  std::vector<int64_t> shape(x.dim(), 1);
  shape[0] = x.size(0);
  shape.back() = d;
  for (size_t i = 0; i < subs_.size(); ++i) {
    auto h = timed_layer(phases_[i], norms_[i](x), [&](const torch::Tensor& in) { return subs_[i]->forward(in, c); });
    h = masked_dropout(h, dropout_, is_training());
    auto scale = ss.narrow(1, static_cast<int64_t>(2 * i) * d, d).view(shape);
    auto shift = ss.narrow(1, static_cast<int64_t>(2 * i + 1) * d, d).view(shape);
    x = torch::addcmul(x + shift, h, 1 + scale);
  }
  return x;
}

namespace {
constexpr double kGuidanceScale = 100;
}  // namespace

DenoiserImpl::DenoiserImpl(const Config& config) {
  ConfigNode n(config, "denoiser");
  dim_ = n.get_int("dim");
  channels_ = n.get_int("latent_channels");
  groups_ = n.get_int("latent_groups");
  const int64_t layers = n.get_int("layers");
  const double dropout = n.get_double("dropout");
  in_ = register_module("input", torch::nn::Sequential(torch::nn::Linear(channels_, dim_), torch::nn::ReLU(),
                                                       torch::nn::Linear(dim_, dim_)));
  time_mlp_ = register_module(
      "time", torch::nn::Sequential(torch::nn::Linear(dim_, dim_), torch::nn::SiLU(), torch::nn::Linear(dim_, dim_)));
  if (n.get_bool("guidance_input")) {
    guidance_mlp_ = register_module("guidance", torch::nn::Sequential(torch::nn::Linear(dim_, dim_), torch::nn::SiLU(),
                                                                      torch::nn::Linear(dim_, dim_)));
    // A student starts as its teacher: the weight's embedding adds nothing until it learns to.
    torch::NoGradGuard g;
    auto last = guidance_mlp_->ptr<torch::nn::LinearImpl>(2);
    last->weight.zero_();
    last->bias.zero_();
  }
  group_embedding_ = register_parameter("group_embedding", torch::randn({groups_, dim_}) * 0.02);
  for (int64_t i = 0; i < layers / 2; ++i)
    in_blocks_.push_back(register_module("in" + std::to_string(i), DenoiserBlock(config, dim_, dropout, false)));
  if (layers % 2) middle_ = register_module("middle", DenoiserBlock(config, dim_, dropout, false));
  for (int64_t i = 0; i < layers / 2; ++i)
    out_blocks_.push_back(register_module("out" + std::to_string(i), DenoiserBlock(config, dim_, dropout, true)));
  out_norm_ = register_module("out_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim_})));
  out_ = register_module("out", torch::nn::Sequential(torch::nn::Linear(dim_, dim_), torch::nn::SiLU(),
                                                      torch::nn::Linear(dim_, channels_)));
}

torch::Tensor DenoiserImpl::forward(const torch::Tensor& z, const torch::Tensor& t, Conditions c) {
  if (z.dim() != 4 || z.size(2) != groups_ || z.size(3) != channels_)
    throw Error("denoiser: expected latents [B, T', " + std::to_string(groups_) + ", " + std::to_string(channels_) +
                "]");
  const int64_t tp = z.size(1);
  c.time = time_mlp_->forward(sinusoidal_embedding(t, dim_));
  if (guidance_mlp_) {
    if (!c.guidance.defined() || c.guidance.dim() != 1 || c.guidance.size(0) != z.size(0))
      throw Error(ErrorCode::kInternal, "denoiser",
                  "a model with denoiser.guidance_input needs the guidance weight of each row");
    // Weights of a few units apart on the scale the timestep embedding resolves (steps of 1).
    c.time = c.time + guidance_mlp_->forward(sinusoidal_embedding(c.guidance * kGuidanceScale, dim_));
  }
  auto pos = sinusoidal_embedding(torch::arange(tp), dim_).view({1, tp, 1, dim_});
  auto x = in_->forward(z) + pos + group_embedding_.view({1, 1, groups_, dim_});
  std::vector<torch::Tensor> skips;
  for (auto& blk : in_blocks_) {
    x = blk(x, c);
    skips.push_back(x);
  }
  if (middle_) x = middle_(x, c);
  for (auto& blk : out_blocks_) {
    x = blk(x, c, skips.back());
    skips.pop_back();
  }
  return out_->forward(out_norm_(x));
}

}  // namespace effort
