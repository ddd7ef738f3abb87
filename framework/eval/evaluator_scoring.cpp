#include "framework/eval/evaluator_scoring.h"

#include <map>

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"

namespace effort {

const std::string& caption_for(const ScoringClip& clip, int k) {
  if (clip.captions.empty()) throw Error(ErrorCode::kInternal, "standard", clip.id + " has no caption");
  return clip.captions[static_cast<size_t>(k) % clip.captions.size()];
}

std::vector<Embeddings> texts_by_repeat(EvaluatorRun& evaluator, const std::vector<ScoringClip>& clips, const std::vector<int>& ks) {
  // Each distinct caption is embedded once.
  std::map<std::string, size_t> index;
  std::vector<std::string> unique;
  for (int k : ks)
    for (const auto& c : clips)
      if (index.emplace(caption_for(c, k), unique.size()).second) unique.push_back(caption_for(c, k));
  const Embeddings emb = evaluator.embed_texts(unique);
  std::vector<Embeddings> out;
  for (int k : ks) {
    Embeddings e;
    for (const auto& c : clips) e.push_back(emb[index.at(caption_for(c, k))]);
    out.push_back(std::move(e));
  }
  return out;
}

RealScoring score_real_clips(EvaluatorRun& evaluator, std::vector<ScoringClip> clips, int repeats, const QualityOptions& o) {
  if (clips.size() < 2) throw Error(ErrorCode::kInvalidArgument, "standard", "at least 2 real clips are needed, got " + std::to_string(clips.size()));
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
  QualitySet set;
  set.name = "real test vs real test";
  set.resample_fid = true;
  std::vector<int> ks;
  for (int r = 0; r < repeats; ++r) ks.push_back(r);
  set.texts = texts_by_repeat(evaluator, s.clips, ks);
  set.motions.assign(static_cast<size_t>(repeats), s.motions);
  set.plausibility.assign(static_cast<size_t>(repeats), plausibility);
  s.row = score_quality(set, s.gaussian, s.keys, o);
  return s;
}

}  // namespace effort
