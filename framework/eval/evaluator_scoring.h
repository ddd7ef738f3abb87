#pragma once
// The real clips as the evaluator sees them: their embeddings, Gaussian and captions, the sanity
// row every standard evaluation prints (real test against real test) and the evaluator's content
// and style retrieval. Shared by `effort train-evaluator` (its report on the test split) and
// `effort eval standard`.
#include <string>
#include <vector>

#include "framework/eval/evaluator_run.h"
#include "framework/eval/standard.h"

namespace effort {

struct RealScoring {
  std::vector<ScoringClip> clips;
  std::vector<std::string> keys;  // per clip
  Embeddings motions;             // per clip
  Gaussian gaussian;              // of `motions`
  LabelRetrieval retrieval;
  QualityRow row;                 // real against real: FID on resamples, R-precision, ...
};

/// Which of clip `clip`'s captions repeat (or sampling seed) `k` uses.
const std::string& caption_for(const ScoringClip& clip, int k);

/// Embeds the clips and scores them against themselves over `repeats`; an Error if fewer than 2.
RealScoring score_real_clips(EvaluatorRun& evaluator, std::vector<ScoringClip> clips, int repeats, const QualityOptions& options);

/// One text embedding per clip for each repeat k (caption_for(clip, k)).
std::vector<Embeddings> texts_by_repeat(EvaluatorRun& evaluator, const std::vector<ScoringClip>& clips, const std::vector<int>& ks);

}  // namespace effort
