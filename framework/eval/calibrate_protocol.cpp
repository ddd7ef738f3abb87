#include "framework/eval/calibrate_protocol.h"

#include <cstdio>
#include "framework/core/json.h"
#include "framework/eval/protocol_command.h"

#include <map>
#include <random>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/data/captions.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/eval/degradations.h"
#include "framework/eval/evaluator_scoring.h"
#include "framework/eval/standard_protocol.h"
#include "framework/motion/humanml3d.h"

namespace effort {

Calibration run_calibration(EvaluatorRun& evaluator, const CalibrateOptions& o) {
  check_floor_split(o.split, o.floor_split);
  Config cfg = evaluator.config();
  cfg.set("data.augmented", YAML::Node(false), Source{"eval calibrate"});
  cfg.set("data.warped", YAML::Node(false), Source{"eval calibrate"});
  if (!o.data_root.empty()) cfg.set("data.root", YAML::Node(o.data_root), Source{"eval calibrate"});
  const int multiple = evaluator.frame_multiple();
  const int min_frames = static_cast<int>(cfg.at("data.min_frames").as<long>());
  const int max_frames = static_cast<int>(cfg.at("data.max_frames").as<long>());
  const auto labels = read_index_labels(cfg.at("data.root").as<std::string>());
  auto test = open_split(cfg, o.split, "eval calibrate");
  std::vector<ScoringClip> all = scoring_clips(*test, labels, multiple, min_frames, max_frames), clips;
  for (size_t i : evenly_spaced(all.size(), o.limit)) clips.push_back(std::move(all[i]));
  key_by_shared_captions(clips);  // among the clips kept
  if (clips.size() >= 2)
    for (const auto& c : clips)
      if (c.content.empty() || c.style.empty())
        throw Error(ErrorCode::kInvalidArgument, test->describe(),
                    c.id + " has no content and style labels (index.csv): captions cannot be swapped by label");
  // The lookup generator's pool, read before anything is scored so that a missing split fails at once.
  auto train_data = open_split(cfg, "train", "eval calibrate");
  const auto train = scoring_clips(*train_data, labels, multiple, min_frames, max_frames);
  if (train.empty()) throw Error(ErrorCode::kInvalidArgument, train_data->describe(), "no usable training clips");
  QualityOptions qo;
  qo.seed = o.seed;
  qo.batch = r_precision_batch(clips);
  RealScoring real = score_real_clips(evaluator, clips, o.repeats, qo);
  Calibration out;
  out.evaluator = evaluator.dir();
  out.split = test->describe();
  out.clips = static_cast<int>(real.clips.size());
  out.repeats = o.repeats;
  auto floor =
      floor_from_split(evaluator, cfg, o.floor_split, o.floor_draws, real, qo, multiple, min_frames, max_frames);
  if (!floor)
    throw Error(ErrorCode::kInvalidArgument, "--floor-split",
                "no floor could be drawn from " + o.floor_split + ": calibration reads every rung against it");
  out.floor = *floor;
  out.sanity.push_back(real.row);

  const SkeletonDef& sk = SkeletonDef::builtin();
  const size_t n = real.clips.size();
  // A set of motions standing for the real clips, scored against them with `texts` as captions.
  auto score = [&](const std::string& name, const std::vector<ScoringClip>& motions, const Embeddings& texts) {
    const EmbeddedClips e = embed_clips(evaluator, motions);
    QualitySet set;
    set.name = name;
    set.motions.assign(static_cast<size_t>(o.repeats), e.motions);
    set.texts.assign(static_cast<size_t>(o.repeats), texts);
    set.measures.assign(static_cast<size_t>(o.repeats), e.measures);
    set.seed_of_repeat.assign(static_cast<size_t>(o.repeats), 0);  // one set: repeats only re-batch it
    return score_quality(set, real.reference, qo);
  };
  auto degraded = [&](const std::function<Joints(const Joints&, std::mt19937_64&)>& apply, uint64_t salt) {
    std::vector<ScoringClip> motions = real.clips;
    for (size_t i = 0; i < n; ++i) {
      std::mt19937_64 rng(o.seed * 1000003u + salt * 7919u + i);
      const Joints j = apply(hml::recover_from_ric(real.clips[i].features), rng);
      hml::FeatureOptions fo;
      fo.retarget = false;  // the defect is what is scored: nothing re-fits the bones
      motions[i].features = cut_features(hml::extract_features(j, sk, fo).features, multiple, max_frames);
      if (motions[i].frames() < multiple)
        throw Error(ErrorCode::kInvalidArgument, real.clips[i].id,
                    std::to_string(motions[i].frames()) + " frames after a degradation, fewer than the evaluator's " +
                        std::to_string(multiple));
    }
    return motions;
  };
  out.sanity.push_back(score("real clips through joints and back",
                             degraded([](const Joints& j, std::mt19937_64&) { return j; }, 0), real.texts));
  out.sanity.back().name = "real clips through joints and back";

  const auto ladder = calibration_ladder(sk);
  Progress progress("eval calibrate", static_cast<long>(ladder.size() + 3), "rungs");
  uint64_t salt = 1;
  for (const auto& d : ladder) {
    out.rows.push_back(
        {d.family, d.level, d.rank, score(d.family + ": " + d.level, degraded(d.apply, salt++), real.texts)});
    progress.advance(1);
  }
  // Captions swapped: the real motions scored against another clip's caption, of another content
  // in the same style, or of the same content in another style (any other where none is).
  auto swapped = [&](bool same_style) {
    std::vector<std::string> captions;
    std::mt19937_64 rng(o.seed * 31u + (same_style ? 1 : 2));
    for (size_t i = 0; i < n; ++i) {
      const ScoringClip& c = real.clips[i];
      std::vector<size_t> fit, other;
      for (size_t k = 0; k < n; ++k) {
        const ScoringClip& x = real.clips[k];
        const bool differs = same_style ? x.content != c.content : x.style != c.style;
        if (!differs) continue;
        other.push_back(k);
        if (same_style ? x.style == c.style : x.content == c.content) fit.push_back(k);
      }
      const auto& from = fit.empty() ? other : fit;
      if (from.empty())
        throw Error(ErrorCode::kInvalidArgument, out.split,
                    "captions cannot be swapped: the clips have no content and style labels to tell them apart");
      if (fit.empty()) ++out.skipped;
      captions.push_back(real.clips[from[rng() % from.size()]].caption);
    }
    return evaluator.embed_texts(captions);
  };
  out.rows.push_back(
      {"content swapped", "another content, same style", 1, score("content swapped", real.clips, swapped(true))});
  progress.advance(1);
  out.rows.push_back(
      {"style swapped", "same content, another style", 1, score("style swapped", real.clips, swapped(false))});
  progress.advance(1);
  // The lookup generator: for each clip, a training clip with its caption (else its labels).
  std::map<std::string, std::vector<size_t>> by_caption, by_labels;
  for (size_t k = 0; k < train.size(); ++k) {
    for (const auto& c : train[k].captions) by_caption[c].push_back(k);
    by_labels[train[k].content + "/" + train[k].style].push_back(k);
  }
  std::vector<ScoringClip> looked_up;
  std::mt19937_64 rng(o.seed * 977u);
  int unmatched = 0;
  for (const auto& c : real.clips) {
    const std::vector<size_t>* from = nullptr;
    if (auto it = by_caption.find(c.caption); it != by_caption.end())
      from = &it->second;
    else if (auto jt = by_labels.find(c.content + "/" + c.style); jt != by_labels.end())
      from = &jt->second, ++unmatched;
    const size_t k = from ? (*from)[rng() % from->size()] : rng() % train.size();
    if (!from) ++unmatched;
    looked_up.push_back(train[k]);
  }
  if (unmatched) log::info("lookup generator: ", unmatched, " clip(s) with no training clip of their caption");
  out.skipped += unmatched;
  out.rows.push_back(
      {"lookup generator", "a training clip of the same caption", 1, score("lookup generator", looked_up, real.texts)});
  progress.finish(std::to_string(out.rows.size()) + " rungs");
  out.checks = calibration_checks(out.rows, out.floor);
  return out;
}

namespace {

Schema calibrate_flags() {
  Schema s;
  common_flag(s, "evaluator");
  common_flag(s, "out");
  common_flag(s, "data");
  s.integer("floor-draws", 20, 2, 1000, "samples of the floor split, as many as the scored clips each");
  text_flag(s, "floor-split", "the split the floor is drawn from (none: no floor)");
  s.integer("limit", 0, 0, 1000000, "clips scored, evenly spaced over the split (0: all)");
  s.integer("repeats", 3, 1, 1000, "repeats (each scores one sampling seed's motions)");
  common_flag(s, "split");
  common_flag(s, "threads");
  common_flag(s, "json");
  return s;
}

int run_calibrate_command(const Args& args) {
  args.require("out");
  if (!args.positional().empty())
    throw Error(ErrorCode::kInvalidArgument, "eval calibrate",
                "unexpected argument '" + args.positional()[0] + "' (calibration scores real clips: no run settings)");
  EvaluatorRun evaluator(args.require("evaluator"));
  CalibrateOptions o;
  o.split = split_flag(args, "split", "test");
  o.floor_split = split_flag(args, "floor-split", o.split == "val" ? "test" : "val");
  o.floor_draws = args.integer("floor-draws");
  o.data_root = args.text("data");
  o.limit = args.integer("limit");
  o.repeats = args.integer("repeats");
  Calibration c = run_calibration(evaluator, o);
  write_protocol_result(args, "calibration", c.to_json());
  if (!args.has("json")) std::printf("%s", c.to_text().c_str());
  return 0;
}

}  // namespace

EFFORT_PROTOCOL_COMMAND(
    "calibrate",
    "which metric sees which defect: the real test clips after a ladder of degradations, beside the real floor",
    "  Scores the real clips exactly like a generated row after: joint noise 0.5 / 1 / 2 / 5 cm, dropped and\n  "
    "duplicated frames 10 / 25 / 50 %, time reversal, frozen parts (left arm, both arms, whole body), slower\n  x0.85 "
    "/ x0.7, faster x1.15 / x1.3, left-right mirroring, sliding feet 0.5 / 1 / 2 cm a frame, captions swapped to "
    "another content of the same\n  style and to another style of the same content, and a lookup generator (a training "
    "clip of the same\n  caption). A check per (metric, family): ordered when the metric gets worse at every level and "
    "its strongest\n  level is past the floor's mean by more than 3 floor sd. Writes OUT/calibration.json.",
    calibrate_flags(), run_calibrate_command);

}  // namespace effort
