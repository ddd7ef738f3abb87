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
  Embeddings texts;               // per clip: its `caption`
  Gaussian gaussian;              // of `motions`
  LabelRetrieval retrieval;
  QualityRow row;  // real against real: FID on resamples, R-precision, ...
};

/// Embeds the clips and scores them against themselves over `repeats`; an Error if fewer than 2.
RealScoring score_real_clips(EvaluatorRun& evaluator, std::vector<ScoringClip> clips, int repeats,
                             const QualityOptions& options);

}  // namespace effort
