#pragma once
// What the denoiser's sub-layers see besides the latents: text token states, effort metrics,
// padding masks and the timestep embedding. Plugin interfaces of the model live here too.
#include <torch/torch.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace effort {

/// Per-batch conditioning of one denoiser forward pass.
struct Conditions {
  torch::Tensor text;       // [B, L, Dt] token states
  torch::Tensor text_pad;   // [B, L] bool, true = padding
  torch::Tensor effort;     // [B, G, Np] metrics relative to the baseline table (1 = typical)
  torch::Tensor frame_pad;  // [B, T'] bool, true = beyond the motion's length
  torch::Tensor time;       // [B, D] timestep embedding (with the guidance weight's, for a student)
  torch::Tensor guidance;   // [B] the classifier-free guidance weight a distilled student is asked
                            // for (undefined for a model that takes none)
};

/// A denoiser sub-layer (kind "denoiser"): maps LN(x) [B, T', G, D] to an update of the same shape.
class SubLayer : public torch::nn::Module {
 public:
  static constexpr const char* kKind = "denoiser";
  virtual torch::Tensor forward(const torch::Tensor& x, const Conditions& c) = 0;
  /// False when the layer has nothing to add (a metric layer under text-only conditioning).
  virtual bool active() const { return true; }
  /// Parameters the layer knows get no gradient (names, or prefixes ending in '*'), which the
  /// conformance kit then does not count against it; each needs a reason in the plugin.
  virtual std::vector<std::string> inert_parameters() const { return {}; }
};

/// How effort reaches the model (kind "conditioning"): a metric sub-layer, or nothing.
class Conditioning : public SubLayer {
 public:
  static constexpr const char* kKind = "conditioning";
  /// Which metric columns (0 = peak, 1 = collective) the model is fed.
  virtual std::vector<int64_t> metric_columns() const = 0;
  /// False for text-only conditioning and the adverb baseline: the block then has no metric layer.
  virtual bool uses_effort() const { return true; }
  /// The caption the model is trained and sampled with; the adverb baseline adds speed adverbs
  /// from `speed` (the effort relative to typical: 1 = normal).
  virtual std::string caption(const std::string& text, double speed) const { return text; }
};

/// Token states of a batch of captions.
struct TextStates {
  torch::Tensor states;  // [B, L, D]
  torch::Tensor pad;     // [B, L] bool, true = padding
};

/// A text encoder (kind "text").
class TextEncoder : public torch::nn::Module {
 public:
  static constexpr const char* kKind = "text";
  virtual TextStates encode(const std::vector<std::string>& captions) = 0;
  virtual int64_t dim() const = 0;
  virtual bool trainable() const = 0;
  /// Builds whatever the encoder learns from the training captions (a vocabulary), once.
  virtual void fit(const std::vector<std::string>& captions) {}
  /// Files it needs beside the weights in a run directory (vocabulary), saved and loaded by name.
  virtual void save_extra(const std::string& dir) const {}
  virtual void load_extra(const std::string& dir) {}
  /// The words of `caption` it cannot represent (read as an unknown token), each once, in the
  /// order they appear: a prompt's words the model never learned are named to the user rather
  /// than silently ignored. Empty for an encoder that reads any text (CLIP's byte-level BPE).
  virtual std::vector<std::string> unknown_words(const std::string& caption) const { return {}; }
  /// The words it knows, in token order (special tokens excluded); empty for an open vocabulary.
  virtual std::vector<std::string> vocabulary() const { return {}; }
};

/// The whole batch that a shard of rows belongs to. A loss divides by these totals, so that a
/// rank's loss is its share of the whole batch's loss and the shares sum to it exactly; zero
/// fields mean the rows are the whole batch.
struct BatchTotals {
  int64_t rows = 0, frames = 0;
};

/// The decoder linearised at one set of latents [B, T', G, C]: its output there [B, T, F] (no
/// autograd graph), and the vector-Jacobian products of that output for R cotangents at once,
/// [R, B, T, F] -> [R, B, T', G, C] (the effort term's Jacobian: one cotangent per metric).
struct DecoderLinearisation {
  torch::Tensor output;
  std::function<torch::Tensor(const torch::Tensor& cotangents)> vjp;
};

/// A motion autoencoder (kind "vae"): normalised features [B, T, 263] <-> latents [B, T/4, G, C].
class MotionVae : public torch::nn::Module {
 public:
  static constexpr const char* kKind = "vae";
  struct Encoded {
    torch::Tensor mean, logvar;
  };
  virtual Encoded encode(const torch::Tensor& features) = 0;
  virtual torch::Tensor decode(const torch::Tensor& latents) = 0;
  /// By default one decode with its autograd graph and one backward pass per cotangent; a
  /// plugin whose decoder it can differentiate by hand overrides it with one backward pass
  /// batched over the cotangents.
  virtual DecoderLinearisation linearise_decoder(const torch::Tensor& latents);
  virtual int64_t latent_channels() const = 0;
  virtual int64_t latent_groups() const = 0;
  virtual int64_t downsample() const = 0;
  /// Training loss of one batch: reconstruction terms + KL, masked by `frame_mask` [B, T] (true = valid).
  virtual torch::Tensor loss(const torch::Tensor& features, const torch::Tensor& frame_mask,
                             std::map<std::string, double>* parts = nullptr, BatchTotals totals = {}) = 0;
};

}  // namespace effort
