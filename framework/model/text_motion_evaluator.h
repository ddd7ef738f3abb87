#pragma once
// The plugin interface of a text-motion evaluator (kind "evaluator"): a motion encoder and a text
// encoder that embed into one space, trained contrastively on real motions and used only to
// score generated ones (FID, R-precision, MM-Dist, Diversity, MultiModality). It shares nothing
// with the generator but the feature pipeline: its own weights, vocabulary and statistics.
#include <torch/torch.h>

#include <string>
#include <vector>

namespace effort {

/// Embeds motions and captions; implementations register with EFFORT_REGISTER(TextMotionEvaluator, ...).
class TextMotionEvaluator : public torch::nn::Module {
 public:
  static constexpr const char* kKind = "evaluator";
  /// Normalised HumanML3D features [B, T, 263] (rows padded past `lengths`) -> [B, E]. A row's
  /// embedding does not depend on the batch it is in.
  virtual torch::Tensor embed_motion(const torch::Tensor& features, const std::vector<int>& lengths) = 0;
  /// Captions -> [B, E].
  virtual torch::Tensor embed_text(const std::vector<std::string>& captions) = 0;
  /// The training loss of paired embeddings (row i of each describes the same motion);
  /// `not_negative` [B, B] bool is true where text i also describes motion j (a shared caption),
  /// so that pair is neither a positive nor a negative.
  virtual torch::Tensor loss(const torch::Tensor& motions, const torch::Tensor& texts,
                             const torch::Tensor& not_negative) = 0;
  /// Motion lengths must be multiples of this.
  virtual int frame_multiple() const = 0;
  /// Builds what the text encoder learns from the training captions (a vocabulary), once.
  virtual void fit(const std::vector<std::string>& captions) {}
  virtual void save_extra(const std::string& dir) const {}
  virtual void load_extra(const std::string& dir) {}
};

}  // namespace effort
