// How effort metrics condition the denoiser (kind "conditioning"): EMA (paper III-C), a global
// embedding variant, text only, and the adverb-in-text baseline.
#include <cmath>

#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/model/attention.h"
#include "framework/model/conditions.h"

namespace effort {
namespace {

Schema metric_schema() {
  return Schema()
      .string_list("metrics", {"peak", "collective"},
                   "which effort metrics are fed (paper ablations: [peak], [collective])", {"peak", "collective"}, 1)
      .number("attn_dropout", 0.1, 0, 0.9, "dropout on the attention weights");
}

std::vector<int64_t> columns(const ConfigNode& n) {
  std::vector<int64_t> cols;
  for (const auto& m : n.get_strings("metrics")) cols.push_back(m == "peak" ? 0 : 1);
  return cols;
}

int64_t groups_of(const ConfigNode& n) { return ConfigNode(n.config(), "denoiser").get_int("latent_groups"); }
int64_t dim_of(const ConfigNode& n) { return ConfigNode(n.config(), "denoiser").get_int("dim"); }
int64_t heads_of(const ConfigNode& n) { return ConfigNode(n.config(), "denoiser").get_int("heads"); }

/// Effort Metric Attention: per-region metric tokens (Linear(Np->D) + region identity, LN) are
/// the keys and values; every latent token queries them; softmax over the regions. With
/// scope own_region, latent group g (the same body part as effort region g) reads only region
/// g's token, so one region's request reaches the other groups only through the denoiser's own
/// skeletal attention (an option of the anatomical-control work, issue 12).
class EffortMetricAttention : public Conditioning {
 public:
  static Schema schema() {
    return metric_schema()
        .string("scope", "all", "which region tokens a latent group reads: all (the paper) or only its own region's",
                {"all", "own_region"})
        .number(
            "token_dropout", 0, 0, 0.9,
            "training only: the chance that one region's metric token is replaced by a learned 'unspecified' token");
  }
  explicit EffortMetricAttention(const ConfigNode& n)
      : cols_(columns(n)),
        own_region_(n.get_string("scope") == "own_region"),
        token_dropout_(n.get_double("token_dropout")) {
    const int64_t d = dim_of(n), g = groups_of(n);
    // Not a buffer: it is derived from the config, so checkpoints need not carry it.
    col_index_ = torch::tensor(cols_, torch::kLong);
    embed_ = register_module("embed", torch::nn::Linear(static_cast<int64_t>(cols_.size()), d));
    region_ = register_parameter("region_identity", torch::randn({1, g, d}) * 0.02);
    // Registered only when used, so that runs trained without it keep loading.
    if (token_dropout_ > 0) unspecified_ = register_parameter("unspecified", torch::randn({1, 1, d}) * 0.02);
    norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    attn_ = register_module("attn", MultiHeadAttention(d, heads_of(n), d, n.get_double("attn_dropout")));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions& c) override {
    const int64_t b = x.size(0), t = x.size(1), g = x.size(2), d = x.size(3);
    auto metrics = c.effort.index_select(2, col_index_);  // [B, Ng, Np]
    auto tokens = embed_(metrics);
    if (token_dropout_ > 0 && is_training()) {
      // A region whose token is gone can only be read from the text and the other regions, so
      // the model cannot lean on the regions' usual agreement to read any one of them.
      auto gone = torch::rand({tokens.size(0), tokens.size(1), 1}) < token_dropout_;
      tokens = torch::where(gone, unspecified_.expand_as(tokens), tokens);
    }
    auto kv = norm_(tokens + region_);
    if (!own_region_) return attn_(x.reshape({b, t * g, d}), kv).view({b, t, g, d});
    if (kv.size(1) != g)
      throw Error(ErrorCode::kConfig, "conditioning.scope",
                  "own_region needs one effort region per latent group: " + std::to_string(kv.size(1)) + " regions, " +
                      std::to_string(g) + " groups");
    // Each (sample, group) is its own attention problem over the single token of its region.
    auto q = x.permute({0, 2, 1, 3}).reshape({b * g, t, d});
    return attn_(q, kv.reshape({b * g, 1, d})).view({b, g, t, d}).permute({0, 2, 1, 3}).contiguous();
  }
  std::vector<int64_t> metric_columns() const override { return cols_; }

 private:
  std::vector<int64_t> cols_;
  bool own_region_ = false;
  double token_dropout_ = 0;
  torch::Tensor col_index_, unspecified_;
  torch::nn::Linear embed_{nullptr};
  torch::Tensor region_;
  torch::nn::LayerNorm norm_{nullptr};
  MultiHeadAttention attn_{nullptr};
};

/// Global embedding: all Ng*Np metrics flattened into one token, no region identity.
class GlobalEffortEmbedding : public Conditioning {
 public:
  static Schema schema() { return metric_schema(); }
  explicit GlobalEffortEmbedding(const ConfigNode& n) : cols_(columns(n)) {
    const int64_t d = dim_of(n), g = groups_of(n);
    // Not a buffer: it is derived from the config, so checkpoints need not carry it.
    col_index_ = torch::tensor(cols_, torch::kLong);
    embed_ = register_module("embed", torch::nn::Linear(g * static_cast<int64_t>(cols_.size()), d));
    norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    attn_ = register_module("attn", MultiHeadAttention(d, heads_of(n), d, n.get_double("attn_dropout")));
  }
  torch::Tensor forward(const torch::Tensor& x, const Conditions& c) override {
    const int64_t b = x.size(0), t = x.size(1), g = x.size(2), d = x.size(3);
    auto metrics = c.effort.index_select(2, col_index_).reshape({b, -1});
    auto kv = norm_(embed_(metrics)).unsqueeze(1);  // [B, 1, D]
    return attn_(x.reshape({b, t * g, d}), kv).view({b, t, g, d});
  }
  std::vector<int64_t> metric_columns() const override { return cols_; }
  // Attention over its one token: the softmax is 1 whatever the query and key, so their
  // projections learn nothing. They stay, so that the runs trained with them keep loading.
  std::vector<std::string> inert_parameters() const override { return {"attn.wq.*", "attn.wk.*"}; }

 private:
  std::vector<int64_t> cols_;
  torch::Tensor col_index_;
  torch::nn::Linear embed_{nullptr};
  torch::nn::LayerNorm norm_{nullptr};
  MultiHeadAttention attn_{nullptr};
};

/// Text only: no metric input at all.
class NoConditioning : public Conditioning {
 public:
  static Schema schema() { return Schema(); }
  explicit NoConditioning(const ConfigNode&) {}
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return torch::zeros_like(x); }
  std::vector<int64_t> metric_columns() const override { return {}; }
  bool uses_effort() const override { return false; }
};

/// The SALAD-style baseline: effort only as speed adverbs in the caption (paper Fig. 3):
/// 0.7 extremely slowly, 0.8 very slowly, 0.9 slowly, 1.0 none, 1.1 fast, 1.2 very fast,
/// 1.3 extremely fast; a speed between two levels takes the nearer.
class AdverbText : public Conditioning {
 public:
  static Schema schema() { return Schema(); }
  explicit AdverbText(const ConfigNode&) {}
  torch::Tensor forward(const torch::Tensor& x, const Conditions&) override { return torch::zeros_like(x); }
  std::vector<int64_t> metric_columns() const override { return {}; }
  bool uses_effort() const override { return false; }
  std::string caption(const std::string& text, double speed) const override {
    static const char* adverbs[] = {"extremely slowly", "very slowly",   "slowly", "", "fast",
                                    "very fast",        "extremely fast"};
    if (!std::isfinite(speed)) throw Error("adverb_text: speed must be finite");
    long level = std::lround((speed - 1.0) / 0.1);
    level = std::max(-3L, std::min(3L, level));
    std::string adverb = adverbs[level + 3];
    if (adverb.empty()) return text;
    std::string t = text;
    while (!t.empty() && (t.back() == '.' || t.back() == ' ')) t.pop_back();
    return t + " " + adverb + ".";
  }
};

}  // namespace

EFFORT_REGISTER(Conditioning, "ema", EffortMetricAttention,
                "Effort Metric Attention: per-region metric tokens as keys/values (paper III-C)");
EFFORT_REGISTER(Conditioning, "global_embedding", GlobalEffortEmbedding,
                "all metrics flattened into one token, no region identity");
EFFORT_REGISTER(Conditioning, "none", NoConditioning, "text only: no effort input");
EFFORT_REGISTER(Conditioning, "adverb_text", AdverbText,
                "SALAD-style baseline: effort as speed adverbs in the caption");

EFFORT_EXPERIMENT_SECTION(plugin_field("conditioning", "conditioning", "ema",
                                       "how effort metrics reach the denoiser (a `conditioning` plugin)"));

}  // namespace effort
