#include "framework/eval/evaluator_scoring.h"

#include <algorithm>
#include <numeric>
#include <random>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/data/captions.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"

namespace effort {

EmbeddedClips embed_clips(EvaluatorRun& evaluator, const std::vector<ScoringClip>& clips) {
  EmbeddedClips e;
  std::vector<const NdArray*> features;
  std::vector<std::string> captions;
  for (const auto& c : clips) {
    features.push_back(&c.features);
    captions.push_back(c.caption);
    e.measures.push_back(measure_motion(hml::recover_from_ric(c.features), SkeletonDef::builtin()));
  }
  e.motions = evaluator.embed_motions(features);
  e.texts = evaluator.embed_texts(captions);
  return e;
}

RealScoring score_real_clips(EvaluatorRun& evaluator, std::vector<ScoringClip> clips, int repeats,
                             const QualityOptions& o) {
  if (clips.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, "standard",
                "at least 2 real clips are needed, got " + std::to_string(clips.size()));
  RealScoring s;
  s.clips = std::move(clips);
  EmbeddedClips e = embed_clips(evaluator, s.clips);
  s.motions = std::move(e.motions);
  s.texts = std::move(e.texts);
  s.measures = std::move(e.measures);
  std::vector<std::string> keys;
  for (const auto& c : s.clips) keys.push_back(c.key);
  s.reference = quality_reference(s.motions, s.measures, std::move(keys));
  const auto candidates = distinct_captions(s.clips);
  std::vector<std::string> texts;
  for (const auto& c : candidates) texts.push_back(c.second);
  s.retrieval = label_retrieval(s.motions, s.clips, candidates, evaluator.embed_texts(texts));
  QualitySet set;
  set.name = kRealRowName;
  set.resample_fid = true;
  set.texts.assign(static_cast<size_t>(repeats), s.texts);
  set.motions.assign(static_cast<size_t>(repeats), s.motions);
  set.measures.assign(static_cast<size_t>(repeats), s.measures);
  s.row = score_quality(set, s.reference, o);
  return s;
}

RealFloor real_floor(EvaluatorRun& evaluator, const std::vector<ScoringClip>& pool, const RealScoring& real,
                     const std::string& source, int draws, const QualityOptions& o) {
  const size_t n = real.clips.size();
  if (pool.size() < n)
    throw Error(ErrorCode::kInvalidArgument, source,
                std::to_string(pool.size()) + " clips, fewer than the " + std::to_string(n) +
                    " of the reference: an independent sample of the same size cannot be drawn");
  if (draws < 2) throw Error(ErrorCode::kInvalidArgument, "floor", "at least 2 draws are needed for a spread");
  log::info("floor: ", draws, " draws of ", n, " of the ", pool.size(), " ", source, " against the reference");
  const EmbeddedClips all = embed_clips(evaluator, pool);
  std::vector<QualityRow> rows;
  std::mt19937_64 rng(o.seed * 104729u + 17);
  for (int d = 0; d < draws; ++d) {
    std::vector<size_t> order(pool.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    order.resize(n);
    std::sort(order.begin(), order.end());
    QualitySet set;
    set.name = source;
    Embeddings m, t;
    std::vector<MotionMeasures> ms;
    std::vector<std::vector<std::string>> drawn_captions;
    for (size_t i : order) {
      m.push_back(all.motions[i]);
      t.push_back(all.texts[i]);
      ms.push_back(all.measures[i]);
      drawn_captions.push_back(pool[i].captions);
    }
    // Keys of the drawn clips among themselves: clips sharing a caption never meet in one batch.
    const auto groups = shared_caption_groups(drawn_captions);
    for (size_t i = 0; i < order.size(); ++i) set.keys.push_back(pool[order[groups[i]]].id);
    set.motions = {m};
    set.texts = {t};
    set.measures = {ms};
    QualityOptions od = o;
    od.seed = o.seed + static_cast<uint64_t>(d) * 31u;
    rows.push_back(score_quality(set, real.reference, od));
  }
  RealFloor f;
  f.source = source;
  f.draws = draws;
  f.sample = static_cast<int>(n);
  f.pool = static_cast<int>(pool.size());
  f.row = aggregate_rows("floor: " + source, rows);
  f.row.training_seeds = 0;
  return f;
}

std::optional<RealFloor> floor_from_split(EvaluatorRun& evaluator, const Config& config, const std::string& split,
                                          int draws, const RealScoring& real, const QualityOptions& o, int multiple,
                                          int min_frames, int max_frames) {
  if (draws <= 0) return std::nullopt;
  Config cfg = config;
  cfg.set("data.augmented", YAML::Node(false), Source{"floor"});
  cfg.set("data.warped", YAML::Node(false), Source{"floor"});
  auto data = open_split(cfg, split, "floor");
  const auto pool =
      scoring_clips(*data, read_index_labels(cfg.at("data.root").as<std::string>()), multiple, min_frames, max_frames);
  if (pool.size() < real.clips.size()) {
    log::warn("no floor: ", data->describe(), " has ", pool.size(), " usable clips, fewer than the reference's ",
              real.clips.size());
    return std::nullopt;
  }
  return real_floor(evaluator, pool, real, split + " originals", draws, o);
}

}  // namespace effort
