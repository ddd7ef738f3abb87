#pragma once
// A trained text-motion evaluator (`effort train-evaluator`), opened for scoring: its config,
// weights, vocabulary and the feature statistics it was trained with, all from its own folder.
#include <memory>
#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/eval/text_motion_metrics.h"
#include "framework/motion/npy.h"

namespace effort {

class TextMotionEvaluator;

/// An evaluator run folder, for embedding motions and captions.
class EvaluatorRun {
 public:
  explicit EvaluatorRun(const std::string& dir);
  ~EvaluatorRun();
  /// Embeddings of unnormalised features (T, 263) whose T is a multiple of frame_multiple(), in
  /// batches (an embedding does not depend on its batch).
  Embeddings embed_motions(const std::vector<const NdArray*>& features, int batch = 32);
  Embeddings embed_texts(const std::vector<std::string>& captions, int batch = 64);
  int frame_multiple() const;
  /// Whether `dir` holds a finished evaluator (its evaluator.json report is written last).
  static bool finished(const std::string& dir);
  const std::string& dir() const { return dir_; }
  const Config& config() const { return cfg_; }

 private:
  std::string dir_;
  Config cfg_;
  std::unique_ptr<TextMotionEvaluator> model_;
  NdArray mean_, std_;
};

}  // namespace effort
