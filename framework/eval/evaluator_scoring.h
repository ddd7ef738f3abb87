#pragma once
// The real clips as the evaluator sees them: their embeddings, Gaussian and captions, the sanity
// row every standard evaluation prints (real test against real test) and the evaluator's content
// and style retrieval. Shared by `effort train-evaluator` (its report on the test split) and
// `effort eval standard`.
#include <optional>
#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/eval/evaluator_run.h"
#include "framework/eval/standard.h"

namespace effort {

struct RealScoring {
  std::vector<ScoringClip> clips;
  Embeddings motions;                    // per clip
  Embeddings texts;                      // per clip: its `caption`
  std::vector<MotionMeasures> measures;  // per clip
  QualityReference reference;            // what every row is read against
  LabelRetrieval retrieval;
  QualityRow row;  // real against real: FID on resamples, R-precision, ...
};

/// The features of the clips as the evaluator embeds them, and the measures of their joints.
struct EmbeddedClips {
  Embeddings motions, texts;  // texts: each clip's `caption`
  std::vector<MotionMeasures> measures;
};
EmbeddedClips embed_clips(EvaluatorRun& evaluator, const std::vector<ScoringClip>& clips);

/// Embeds the clips and scores them against themselves over `repeats`; an Error if fewer than 2.
RealScoring score_real_clips(EvaluatorRun& evaluator, std::vector<ScoringClip> clips, int repeats,
                             const QualityOptions& options);

/// The floor: `draws` samples of as many clips as the reference has, drawn without replacement
/// from `pool` (clips of another split), each scored against the reference with its own captions.
/// An Error where the pool is smaller than the reference.
RealFloor real_floor(EvaluatorRun& evaluator, const std::vector<ScoringClip>& pool, const RealScoring& real,
                     const std::string& source, int draws, const QualityOptions& options);

/// The floor from the originals of `split` of the data `config` names (augmented and warped
/// copies left out), cut as the reference's clips are; none (a warning) where that split has
/// fewer usable clips than the reference or `draws` is 0.
std::optional<RealFloor> floor_from_split(EvaluatorRun& evaluator, const Config& config, const std::string& split,
                                          int draws, const RealScoring& real, const QualityOptions& options,
                                          int multiple, int min_frames, int max_frames);

}  // namespace effort
