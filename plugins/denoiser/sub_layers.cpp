// The denoiser's sub-layers (kind "denoiser"); an experiment lists them per block in
// denoiser.block. Each maps LN(x) [B, T', G, D] to an update of the same shape.
#include "framework/core/registry.h"
#include "framework/model/attention.h"
#include "framework/model/conditions.h"

namespace effort {
namespace {

Schema no_fields() { return Schema(); }

/// Self-attention along time, separately for each latent group; padded frames are not attended.
class TemporalAttention : public SubLayer {
 public:
  static Schema schema() { return no_fields(); }
  explicit TemporalAttention(const ConfigNode& n) {
    attn_ = register_module("attn", MultiHeadAttention(n.get_int("dim"), n.get_int("heads")));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions& c) override {
    const int64_t b = x.size(0), t = x.size(1), g = x.size(2), d = x.size(3);
    auto seq = x.permute({0, 2, 1, 3}).reshape({b * g, t, d});
    torch::Tensor pad;
    if (c.frame_pad.defined()) pad = c.frame_pad.unsqueeze(1).expand({b, g, t}).reshape({b * g, t});
    return attn_(seq, seq, pad).view({b, g, t, d}).permute({0, 2, 1, 3});
  }

 private:
  MultiHeadAttention attn_{nullptr};
};

/// Self-attention across the latent groups (body regions) of each frame.
class SkeletalAttention : public SubLayer {
 public:
  static Schema schema() { return no_fields(); }
  explicit SkeletalAttention(const ConfigNode& n) {
    attn_ = register_module("attn", MultiHeadAttention(n.get_int("dim"), n.get_int("heads")));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override {
    const int64_t b = x.size(0), t = x.size(1), g = x.size(2), d = x.size(3);
    auto seq = x.reshape({b * t, g, d});
    return attn_(seq, seq).view({b, t, g, d});
  }

 private:
  MultiHeadAttention attn_{nullptr};
};

/// Cross-attention from every latent token to the caption's token states.
class TextCrossAttention : public SubLayer {
 public:
  static Schema schema() { return no_fields(); }
  explicit TextCrossAttention(const ConfigNode& n) {
    attn_ = register_module("attn", MultiHeadAttention(n.get_int("dim"), n.get_int("heads"), n.get_int("text_dim")));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions& c) override {
    const int64_t b = x.size(0), t = x.size(1), g = x.size(2), d = x.size(3);
    return attn_(x.reshape({b, t * g, d}), c.text, c.text_pad).view({b, t, g, d});
  }

 private:
  MultiHeadAttention attn_{nullptr};
};

/// Position-wise MLP.
class FeedForward : public SubLayer {
 public:
  static Schema schema() { return no_fields(); }
  explicit FeedForward(const ConfigNode& n) {
    int64_t d = n.get_int("dim"), h = d * n.get_int("ff_mult");
    net_ = register_module("net",
                           torch::nn::Sequential(torch::nn::Linear(d, h), torch::nn::GELU(), torch::nn::Linear(h, d)));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return net_->forward(x); }

 private:
  torch::nn::Sequential net_{nullptr};
};

/// The effort layer: whatever the experiment's `conditioning:` plugin is (EMA by default).
class MetricAttention : public SubLayer {
 public:
  static Schema schema() { return no_fields(); }
  explicit MetricAttention(const ConfigNode& n) {
    std::shared_ptr<Conditioning> c(
        Registry<Conditioning>::instance().create(ConfigNode(n.config(), "conditioning")).release());
    cond_ = register_module("cond", c);
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions& c) override { return cond_->forward(x, c); }
  bool active() const override { return cond_->uses_effort(); }
  std::vector<std::string> inert_parameters() const override {
    std::vector<std::string> names;
    for (const std::string& n : cond_->inert_parameters()) names.push_back("cond." + n);
    return names;
  }

 private:
  std::shared_ptr<Conditioning> cond_;
};

}  // namespace

EFFORT_REGISTER(SubLayer, "temporal_attention", TemporalAttention, "self-attention over time within each latent group");
EFFORT_REGISTER(SubLayer, "skeletal_attention", SkeletalAttention,
                "self-attention across latent groups within each frame");
EFFORT_REGISTER(SubLayer, "text_cross_attention", TextCrossAttention,
                "cross-attention from latent tokens to caption token states");
EFFORT_REGISTER(SubLayer, "feed_forward", FeedForward, "position-wise MLP (ff_mult * D hidden, GELU)");
EFFORT_REGISTER(SubLayer, "metric_attention", MetricAttention,
                "the effort layer built from the `conditioning:` plugin");

}  // namespace effort
