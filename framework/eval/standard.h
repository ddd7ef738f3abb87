#pragma once
// The standard text-to-motion evaluation (the EMA paper's Table S3, T2M's protocol) on embeddings
// from the project's evaluator: per set of motions (the real test clips, the VAE's reconstructions
// of them, generated ones), FID, R-precision, MM-Dist, Diversity, MultiModality and the
// plausibility of the joints, each with T2M's 95 % interval over repeats, and the effort error of
// the same motions beside them. Torch-free: the protocol (standard_protocol.h) embeds.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/eval/frechet.h"
#include "framework/eval/text_motion_metrics.h"
#include "framework/motion/joints.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/skeleton.h"

namespace effort {

/// A real clip as the protocol scores it: its first `frames` frames.
struct ScoringClip {
  std::string id;
  NdArray features;  // (frames, 263), unnormalised
  std::vector<std::string> captions;
  std::string caption;         // the one its motions are generated from and scored against
  std::string key;             // its shared-caption group (shared_caption_groups): at most one per R-precision batch
  std::string content, style;  // "" where the data has no labels
  int frames() const { return features.shape.empty() ? 0 : static_cast<int>(features.shape[0]); }
};

/// `limit` indices evenly spaced over 0 .. n-1 (the same ones every time), or all n where `limit`
/// is 0 or at least n.
std::vector<size_t> evenly_spaced(size_t n, int limit);

/// Features (T, D) cut to their first rows: at most `max_frames`, a multiple of `multiple`.
NdArray cut_features(NdArray features, int multiple, int max_frames);

/// Sets each clip's R-precision key: clips sharing a caption (shared_caption_groups) share one.
void key_by_shared_captions(std::vector<ScoringClip>& clips);

/// The clips of `data` with a caption and at least `min_frames` frames once cut to `max_frames`
/// and rounded down to a multiple of `multiple`; labels from `labels` (read_index_labels). Clip k
/// (in order) uses its caption k mod its caption count, so the paraphrases are spread over clips.
std::vector<ScoringClip> scoring_clips(const Dataset& data, const std::map<std::string, ClipLabels>& labels,
                                       int multiple, int min_frames, int max_frames);

/// Content and style retrieval: each motion's nearest caption among every distinct caption of the
/// clips, and whether that caption's clip has the motion's content (style) label.
struct LabelRetrieval {
  double content_pct = 0, style_pct = 0, both_pct = 0;
  int motions = 0, candidates = 0;
  bool labelled = false;  // false where the clips have no labels
};
/// `caption_embeddings[k]` embeds `candidates[k].second` of clip `candidates[k].first`.
LabelRetrieval label_retrieval(const Embeddings& motions, const std::vector<ScoringClip>& clips,
                               const std::vector<std::pair<size_t, std::string>>& candidates,
                               const Embeddings& caption_embeddings);
/// One (clip, caption) per distinct caption of the clips, in order of first appearance.
std::vector<std::pair<size_t, std::string>> distinct_captions(const std::vector<ScoringClip>& clips);

/// What the quality table measures on a motion's joints, beside its evaluator embedding: its
/// plausibility (PFC included) and the kinetic and geometric descriptors behind FID_k and FID_g.
struct MotionMeasures {
  Plausibility plausibility;
  std::vector<float> kinetic, geometric;
};
/// Measures joints recovered from features (metres, Y up, 20 fps).
MotionMeasures measure_motion(const Joints& j, const SkeletonDef& sk);

/// The real set every row is read against: its embeddings' Gaussian, its descriptors' scale and
/// Gaussians, and the R-precision key of each of its clips.
struct QualityReference {
  Gaussian embeddings;
  FeatureScale kinetic_scale, geometric_scale;
  Gaussian kinetic, geometric;  // of the standardised descriptors
  std::vector<std::string> keys;
};
QualityReference quality_reference(const Embeddings& motions, const std::vector<MotionMeasures>& measures,
                                   std::vector<std::string> keys);

/// One set of motions to score, row i of each repeat standing for clip i.
struct QualitySet {
  std::string name;
  std::vector<Embeddings> motions;                    // [repeat][clip]
  std::vector<Embeddings> texts;                      // [repeat][clip]: the caption each motion was made from
  std::vector<std::vector<MotionMeasures>> measures;  // [repeat][clip]
  std::vector<Embeddings> multimodal;                 // [caption][sample]; empty: not measured
  // The R-precision key of each motion (empty: the reference's, motion i standing for its clip i).
  std::vector<std::string> keys;
  // The sampling seed of each repeat (empty: each repeat is its own). Repeats that share a seed
  // score the same motions with other batches and pairs: they are averaged before the interval,
  // which is then over seeds.
  std::vector<int> seed_of_repeat;
  // Also each repeat's FID on a bootstrap resample of the motions (the real row: FID of the real
  // set against itself is 0; a resample shows how far resampling noise alone moves it at this size).
  bool resample_fid = false;
  // The effort error of the named metrics against the request, per repeat (empty: none named).
  std::vector<double> mae_peak, mae_collective;
  std::string effort_term;  // how the motions were sampled ("" for real and reconstructed rows)
};

struct QualityOptions {
  int batch = 32;  // R-precision: one true caption against 31 others (r_precision_batch)
  int diversity_pairs = 300;
  int mm_pairs = 10;  // pairs per caption for MultiModality
  uint64_t seed = 1;
};

/// One row of the quality table. Intervals are Student-t 95 % over what the row's draws are:
/// sampling seeds for a generated row, training seeds for an aggregate of runs, independent real
/// samples for the floor (whose `sd` is then one draw's spread).
struct QualityRow {
  std::string name, effort_term;
  int motions = 0, repeats = 0, r_precision_batches = 0;  // full R-precision batches per repeat
  int training_seeds = 0;                                 // > 0: an aggregate of that many runs
  Interval fid, fid_k, fid_g, top1, top2, top3, mm_dist, diversity, multimodality, fid_resampled;
  bool has_multimodality = false, has_mae = false, has_fid_resampled = false;
  Interval skate, penetration, floating, jerk, bone_deviation, pfc, mae_peak, mae_collective;
  Json to_json() const;
};

/// A metric of a quality row by name, and which way is worse, for generic checks and reports.
/// The name of the row that scores the real clips against themselves (the table's reference).
inline constexpr const char* kRealRowName = "real clips vs themselves";

struct QualityMetric {
  const char* name;
  Interval QualityRow::*field;
  bool higher_is_worse;
  // Better is closer to the real clips' value, on either side (jerk: generated motion can be
  // smoother than mocap as well as shakier); higher_is_worse then says which way defects go.
  bool closer_to_real_is_better = false;
};
/// fid, fid_k, fid_g, top1, top3, mm_dist, foot_skate, penetration, floating, jerk,
/// bone_deviation, pfc (Diversity and MultiModality have no worse direction).
const std::vector<QualityMetric>& quality_metrics();

/// The rows as draws of one thing: each metric's interval over the rows' means (e.g. the runs of
/// several training seeds, or independent real samples).
QualityRow aggregate_rows(const std::string& name, const std::vector<QualityRow>& rows);

/// T2M's R-precision batch of 32, or as many clips as have distinct captions where that is fewer
/// (a small test set); chance is then top-k / batch.
int r_precision_batch(const std::vector<ScoringClip>& clips, int wanted = 32);

/// Scores `set` against the real reference.
QualityRow score_quality(const QualitySet& set, const QualityReference& real, const QualityOptions& options);

/// The floor of the table: independent real samples (clips of another split, as many as the
/// reference has) scored against the reference like a generated set, `draws` times.
struct RealFloor {
  std::string source;  // where the samples come from, e.g. "val originals"
  int draws = 0, sample = 0, pool = 0;
  QualityRow row;  // each interval over the draws; its sd is one draw's spread
  Json to_json() const;
};

/// The quality table as text: the floor first (mean +- one draw's sd), then each row (+- its
/// 95 % interval). Diversity is left out of the text (about sqrt(2) for every non-degenerate set
/// of unit-norm embeddings here) but kept in the JSON.
std::string quality_rows_text(const std::vector<QualityRow>& rows, const RealFloor* floor);

/// Everything `effort eval standard` reports.
struct StandardEval {
  std::string run, evaluator, split, requests;
  int clips = 0, skipped = 0, repeats = 0, seeds = 0, mm_captions = 0, mm_samples = 0, steps = 0;
  int r_precision_batch = 0, r_precision_batches = 0;  // batch size, and full batches per repeat
  LabelRetrieval retrieval;                            // the evaluator on the real clips
  std::optional<RealFloor> floor;                      // absent: not measured (no second split)
  std::vector<QualityRow> rows;
  Json to_json() const;
  std::string to_text() const;
};

}  // namespace effort
