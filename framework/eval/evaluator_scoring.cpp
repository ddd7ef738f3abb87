#include "framework/eval/evaluator_scoring.h"

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"

namespace effort {

RealScoring score_real_clips(EvaluatorRun& evaluator, std::vector<ScoringClip> clips, int repeats,
                             const QualityOptions& o) {
  if (clips.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, "standard",
                "at least 2 real clips are needed, got " + std::to_string(clips.size()));
  RealScoring s;
  s.clips = std::move(clips);
  std::vector<const NdArray*> features;
  std::vector<Plausibility> plausibility;
  for (const auto& c : s.clips) {
    s.keys.push_back(c.key);
    features.push_back(&c.features);
    plausibility.push_back(measure_plausibility(hml::recover_from_ric(c.features), SkeletonDef::builtin()));
  }
  s.motions = evaluator.embed_motions(features);
  s.gaussian = fit_gaussian(s.motions);
  const auto candidates = distinct_captions(s.clips);
  std::vector<std::string> texts;
  for (const auto& c : candidates) texts.push_back(c.second);
  s.retrieval = label_retrieval(s.motions, s.clips, candidates, evaluator.embed_texts(texts));
  std::vector<std::string> used;
  for (const auto& c : s.clips) used.push_back(c.caption);
  s.texts = evaluator.embed_texts(used);
  QualitySet set;
  set.name = "real clips vs themselves";
  set.resample_fid = true;
  set.texts.assign(static_cast<size_t>(repeats), s.texts);
  set.motions.assign(static_cast<size_t>(repeats), s.motions);
  set.plausibility.assign(static_cast<size_t>(repeats), plausibility);
  s.row = score_quality(set, s.gaussian, s.keys, o);
  return s;
}

}  // namespace effort
