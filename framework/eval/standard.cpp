#include "framework/eval/standard.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/eval/protocol_registry.h"
#include "framework/motion/motion_features.h"

namespace effort {

std::vector<size_t> evenly_spaced(size_t n, int limit) {
  std::vector<size_t> out;
  if (limit > 0 && static_cast<size_t>(limit) < n) {
    for (size_t k = 0; k < static_cast<size_t>(limit); ++k) out.push_back(k * n / static_cast<size_t>(limit));
  } else {
    for (size_t k = 0; k < n; ++k) out.push_back(k);
  }
  return out;
}

NdArray cut_features(NdArray f, int multiple, int max_frames) {
  if (multiple < 1) throw Error(ErrorCode::kInternal, "standard", "frame multiple below 1");
  if (f.shape.size() != 2) throw Error(ErrorCode::kInternal, "standard", "features of shape " + f.shape_str());
  const int rows = std::min(static_cast<int>(f.shape[0]), max_frames) / multiple * multiple;
  f.shape[0] = static_cast<size_t>(std::max(rows, 0));
  f.data.resize(f.shape[0] * f.shape[1]);
  return f;
}

void key_by_shared_captions(std::vector<ScoringClip>& clips) {
  std::vector<std::vector<std::string>> captions;
  for (const auto& c : clips) captions.push_back(c.captions);
  const auto groups = shared_caption_groups(captions);
  for (size_t i = 0; i < clips.size(); ++i) clips[i].key = clips[groups[i]].id;
}

std::vector<ScoringClip> scoring_clips(const Dataset& data, const std::map<std::string, ClipLabels>& labels,
                                       int multiple, int min_frames, int max_frames) {
  if (multiple < 1) throw Error(ErrorCode::kInternal, "standard", "frame multiple below 1");
  std::vector<ScoringClip> out;
  for (size_t i = 0; i < data.size(); ++i) {
    const MotionItem& it = data.item(i);
    if (it.captions.empty()) continue;
    const int frames = std::min(it.frames(), max_frames) / multiple * multiple;
    if (frames < min_frames || frames < multiple) continue;
    ScoringClip c;
    c.id = it.id;
    c.features = cut_features(it.features, multiple, max_frames);
    for (const auto& cap : it.captions) c.captions.push_back(cap.text);
    c.caption = c.captions[out.size() % c.captions.size()];
    if (auto l = labels.find(it.id); l != labels.end()) c.content = l->second.content, c.style = l->second.style;
    out.push_back(std::move(c));
  }
  key_by_shared_captions(out);
  return out;
}

std::vector<std::pair<size_t, std::string>> distinct_captions(const std::vector<ScoringClip>& clips) {
  std::vector<std::pair<size_t, std::string>> out;
  std::set<std::string> seen;
  for (size_t i = 0; i < clips.size(); ++i)
    for (const auto& c : clips[i].captions)
      if (seen.insert(c).second) out.push_back({i, c});
  return out;
}

LabelRetrieval label_retrieval(const Embeddings& motions, const std::vector<ScoringClip>& clips,
                               const std::vector<std::pair<size_t, std::string>>& candidates,
                               const Embeddings& caption_embeddings) {
  LabelRetrieval r;
  r.motions = static_cast<int>(motions.size());
  r.candidates = static_cast<int>(candidates.size());
  if (motions.size() != clips.size() || candidates.size() != caption_embeddings.size())
    throw Error(ErrorCode::kInternal, "label retrieval", "embeddings do not pair with their clips or captions");
  r.labelled = !clips.empty() && !candidates.empty();
  for (const auto& c : clips) r.labelled = r.labelled && !c.content.empty() && !c.style.empty();
  if (!r.labelled) return r;
  int content = 0, style = 0, both = 0;
  for (size_t i = 0; i < motions.size(); ++i) {
    size_t best = 0;
    double best_d = 1e300;
    for (size_t k = 0; k < candidates.size(); ++k) {
      const double d = embedding_distance(motions[i], caption_embeddings[k]);
      if (d < best_d) best_d = d, best = k;
    }
    const ScoringClip& hit = clips[candidates[best].first];
    const bool c = hit.content == clips[i].content, s = hit.style == clips[i].style;
    content += c, style += s, both += c && s;
  }
  const double n = static_cast<double>(motions.size());
  r.content_pct = 100.0 * content / n;
  r.style_pct = 100.0 * style / n;
  r.both_pct = 100.0 * both / n;
  return r;
}

int r_precision_batch(const std::vector<ScoringClip>& clips, int wanted) {
  std::set<std::string> keys;
  for (const auto& c : clips) keys.insert(c.key);
  return std::max(1, std::min(wanted, static_cast<int>(keys.size())));
}

MotionMeasures measure_motion(const Joints& j, const SkeletonDef& sk) {
  MotionMeasures m;
  m.plausibility = measure_plausibility(j, sk);
  m.kinetic = kinetic_features(j);
  m.geometric = geometric_features(j, sk);
  return m;
}

namespace {

/// One descriptor (kinetic or geometric) of every motion.
Embeddings descriptors_of(const std::vector<MotionMeasures>& m, std::vector<float> MotionMeasures::*which) {
  Embeddings out;
  for (const auto& x : m) out.push_back(x.*which);
  return out;
}

}  // namespace

QualityReference quality_reference(const Embeddings& motions, const std::vector<MotionMeasures>& measures,
                                   std::vector<std::string> keys) {
  if (measures.size() != motions.size() || keys.size() != motions.size())
    throw Error(ErrorCode::kInternal, "standard", "the reference's embeddings, measures and keys do not pair");
  QualityReference r;
  r.embeddings = fit_gaussian(motions);
  const Embeddings k = descriptors_of(measures, &MotionMeasures::kinetic),
                   g = descriptors_of(measures, &MotionMeasures::geometric);
  r.kinetic_scale = feature_scale(k);
  r.kinetic = fit_gaussian(standardise(k, r.kinetic_scale));
  // A skeleton without SMPL's joints has no geometric descriptor: no FID_g then.
  if (std::all_of(g.begin(), g.end(), [](const std::vector<float>& x) { return !x.empty(); })) {
    r.geometric_scale = feature_scale(g);
    r.geometric = fit_gaussian(standardise(g, r.geometric_scale));
  }
  r.keys = std::move(keys);
  return r;
}

const std::vector<QualityMetric>& quality_metrics() {
  static const std::vector<QualityMetric> m = {
      {"fid", &QualityRow::fid, true},
      {"fid_k", &QualityRow::fid_k, true},
      {"fid_g", &QualityRow::fid_g, true},
      {"top1", &QualityRow::top1, false},
      {"top3", &QualityRow::top3, false},
      {"mm_dist", &QualityRow::mm_dist, true},
      {"foot_skate", &QualityRow::skate, true},
      {"penetration", &QualityRow::penetration, true},
      {"floating", &QualityRow::floating, true},
      {"jerk", &QualityRow::jerk, true, true},
      {"bone_deviation", &QualityRow::bone_deviation, true},
      {"pfc", &QualityRow::pfc, true},
  };
  return m;
}

QualityRow aggregate_rows(const std::string& name, const std::vector<QualityRow>& rows) {
  if (rows.empty()) throw Error(ErrorCode::kInternal, "standard", name + ": no rows to aggregate");
  QualityRow out;
  out.name = name;
  out.effort_term = rows[0].effort_term;
  out.motions = rows[0].motions;
  out.repeats = rows[0].repeats;
  out.r_precision_batches = rows[0].r_precision_batches;
  out.training_seeds = static_cast<int>(rows.size());
  out.has_multimodality = out.has_mae = out.has_fid_resampled = true;
  for (const auto& r : rows) {
    out.has_multimodality = out.has_multimodality && r.has_multimodality;
    out.has_mae = out.has_mae && r.has_mae;
    out.has_fid_resampled = out.has_fid_resampled && r.has_fid_resampled;
  }
  auto over = [&](Interval QualityRow::*f) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back((r.*f).mean);
    out.*f = interval95(v);
  };
  for (Interval QualityRow::*f :
       {&QualityRow::fid, &QualityRow::fid_k, &QualityRow::fid_g, &QualityRow::top1, &QualityRow::top2,
        &QualityRow::top3, &QualityRow::mm_dist, &QualityRow::diversity, &QualityRow::multimodality,
        &QualityRow::fid_resampled, &QualityRow::skate, &QualityRow::penetration, &QualityRow::floating,
        &QualityRow::jerk, &QualityRow::bone_deviation, &QualityRow::pfc, &QualityRow::mae_peak,
        &QualityRow::mae_collective})
    over(f);
  return out;
}

QualityRow score_quality(const QualitySet& set, const QualityReference& real, const QualityOptions& o) {
  QualityRow row;
  row.name = set.name;
  row.effort_term = set.effort_term;
  row.repeats = static_cast<int>(set.motions.size());
  const std::vector<std::string>& keys = set.keys.empty() ? real.keys : set.keys;
  if (set.texts.size() != set.motions.size() || set.measures.size() != set.motions.size())
    throw Error(ErrorCode::kInternal, "standard", set.name + ": repeats of motions, texts and measures differ");
  std::vector<double> fid, fid_k, fid_g, resampled, top[3], mm, div, multi, pl[6];
  for (size_t r = 0; r < set.motions.size(); ++r) {
    const Embeddings& m = set.motions[r];
    if (m.size() != keys.size() || set.texts[r].size() != keys.size() || set.measures[r].size() != keys.size())
      throw Error(ErrorCode::kInternal, "standard",
                  set.name + ": " + std::to_string(m.size()) + " motions for " + std::to_string(keys.size()) + " keys");
    row.motions = static_cast<int>(m.size());
    const uint64_t seed = o.seed * 7919u + r;
    fid.push_back(frechet_distance(fit_gaussian(m), real.embeddings));
    fid_k.push_back(frechet_distance(
        fit_gaussian(standardise(descriptors_of(set.measures[r], &MotionMeasures::kinetic), real.kinetic_scale)),
        real.kinetic));
    const Embeddings g = descriptors_of(set.measures[r], &MotionMeasures::geometric);
    const bool has_g = !real.geometric_scale.mean.empty() &&
                       std::all_of(g.begin(), g.end(), [](const std::vector<float>& x) { return !x.empty(); });
    fid_g.push_back(has_g ? frechet_distance(fit_gaussian(standardise(g, real.geometric_scale)), real.geometric)
                          : std::numeric_limits<double>::quiet_NaN());
    if (set.resample_fid) {
      std::mt19937_64 rng(seed);
      Embeddings drawn;
      for (size_t i = 0; i < m.size(); ++i) drawn.push_back(m[rng() % m.size()]);
      resampled.push_back(frechet_distance(fit_gaussian(drawn), real.embeddings));
    }
    const auto batches = distinct_key_batches(keys, o.batch, seed);
    if (r == 0) row.r_precision_batches = static_cast<int>(batches.size());
    auto rp = r_precision(set.texts[r], m, batches, 3);
    for (int k = 0; k < 3; ++k) top[k].push_back(rp[static_cast<size_t>(k)]);
    std::vector<size_t> all(m.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    mm.push_back(mm_distance(set.texts[r], m, all));
    div.push_back(diversity(m, random_pairs(m.size(), o.diversity_pairs, seed + 1)));
    if (!set.multimodal.empty()) multi.push_back(multimodality(set.multimodal, o.mm_pairs, seed + 2));
    std::vector<Plausibility> each;
    for (const auto& x : set.measures[r]) each.push_back(x.plausibility);
    const Plausibility p = mean_plausibility(each);
    const double v[6] = {p.foot_skate, p.penetration, p.floating, p.jerk, p.bone_deviation, p.pfc};
    for (int k = 0; k < 6; ++k) pl[k].push_back(v[k]);
  }
  // Over seeds: repeats of one seed are averaged first (they share their motions).
  auto over_seeds = [&](const std::vector<double>& v) {
    if (set.seed_of_repeat.empty() || v.empty()) return interval95(v);
    if (set.seed_of_repeat.size() != v.size())
      throw Error(ErrorCode::kInternal, "standard", set.name + ": a seed per repeat is needed");
    std::map<int, std::pair<double, int>> by_seed;
    for (size_t r = 0; r < v.size(); ++r)
      by_seed[set.seed_of_repeat[r]].first += v[r], ++by_seed[set.seed_of_repeat[r]].second;
    std::vector<double> means;
    for (const auto& [seed, sum] : by_seed) means.push_back(sum.first / sum.second);
    return interval95(means);
  };
  row.fid = over_seeds(fid);
  row.fid_k = over_seeds(fid_k);
  row.fid_g = over_seeds(fid_g);
  row.has_fid_resampled = !resampled.empty();
  row.fid_resampled = over_seeds(resampled);
  row.top1 = over_seeds(top[0]);
  row.top2 = over_seeds(top[1]);
  row.top3 = over_seeds(top[2]);
  row.mm_dist = over_seeds(mm);
  row.diversity = over_seeds(div);
  row.has_multimodality = !multi.empty();
  row.multimodality = over_seeds(multi);
  row.skate = over_seeds(pl[0]);
  row.penetration = over_seeds(pl[1]);
  row.floating = over_seeds(pl[2]);
  row.jerk = over_seeds(pl[3]);
  row.bone_deviation = over_seeds(pl[4]);
  row.pfc = over_seeds(pl[5]);
  row.has_mae = !set.mae_peak.empty();
  row.mae_peak = over_seeds(set.mae_peak);
  row.mae_collective = over_seeds(set.mae_collective);
  return row;
}

namespace {

Json interval_json(const Interval& i) {
  return {{"mean", json_number(i.mean)}, {"half", json_number(i.half)}, {"sd", json_number(i.sd)}, {"n", i.n}};
}

std::string pm(const Interval& i, int digits) {
  return std::isfinite(i.half) ? fixed(i.mean, digits) + " +- " + fixed(i.half, digits) : fixed(i.mean, digits);
}

}  // namespace

std::string quality_rows_text(const std::vector<QualityRow>& rows, const RealFloor* floor) {
  std::ostringstream os;
  std::vector<std::pair<std::string, const QualityRow*>> all;
  if (floor) all.push_back({"floor: " + floor->source + " (mean +- sd)", &floor->row});
  for (const auto& r : rows)
    all.push_back(
        {r.training_seeds > 0 ? r.name + " (" + std::to_string(r.training_seeds) + " training seeds)" : r.name, &r});
  // The floor's spread is one draw's (sd); every other row's is its 95 % interval.
  auto cell = [&](const QualityRow* r, Interval QualityRow::*f, int digits) {
    const Interval& i = r->*f;
    if (floor && r == &floor->row) return fixed(i.mean, digits) + " +- " + fixed(i.sd, digits);
    return pm(i, digits);
  };
  char line[640];
  std::snprintf(line, sizeof line, "%-44s %-16s %-16s %-16s %-16s %-16s %-16s %-16s\n", "motions", "FID", "FID_k",
                "FID_g", "R-prec. top-1", "top-3", "MM-Dist", "MultiModality");
  os << line;
  for (const auto& [name, r] : all) {
    std::snprintf(line, sizeof line, "%-44s %-16s %-16s %-16s %-16s %-16s %-16s %-16s\n", name.c_str(),
                  cell(r, &QualityRow::fid, 3).c_str(), cell(r, &QualityRow::fid_k, 2).c_str(),
                  cell(r, &QualityRow::fid_g, 2).c_str(), cell(r, &QualityRow::top1, 3).c_str(),
                  cell(r, &QualityRow::top3, 3).c_str(), cell(r, &QualityRow::mm_dist, 3).c_str(),
                  r->has_multimodality ? cell(r, &QualityRow::multimodality, 3).c_str() : "-");
    os << line;
  }
  std::snprintf(line, sizeof line, "%-44s %-14s %-14s %-14s %-14s %-14s %-10s %-22s\n", "motions", "skate m/frame",
                "penetr. m", "floating m", "jerk m/s^3", "bone dev. m", "PFC", "effort MAE peak / coll.");
  os << line;
  for (const auto& [name, r] : all) {
    std::string mae = r->has_mae ? fixed(r->mae_peak.mean, 4) + " / " + fixed(r->mae_collective.mean, 3) : "-";
    std::snprintf(line, sizeof line, "%-44s %-14s %-14s %-14s %-14s %-14s %-10s %-22s\n", name.c_str(),
                  fixed(r->skate.mean, 4).c_str(), fixed(r->penetration.mean, 4).c_str(),
                  fixed(r->floating.mean, 4).c_str(), fixed(r->jerk.mean, 1).c_str(),
                  fixed(r->bone_deviation.mean, 4).c_str(), fixed(r->pfc.mean, 3).c_str(), mae.c_str());
    os << line;
  }
  return os.str();
}

Json QualityRow::to_json() const {
  return {{"name", name},
          {"effort_term", effort_term},
          {"motions", motions},
          {"repeats", repeats},
          {"training_seeds", training_seeds},
          {"fid", interval_json(fid)},
          {"fid_k", interval_json(fid_k)},
          {"fid_g", interval_json(fid_g)},
          {"fid_resampled", has_fid_resampled ? interval_json(fid_resampled) : Json()},
          {"top1", interval_json(top1)},
          {"top2", interval_json(top2)},
          {"top3", interval_json(top3)},
          {"mm_dist", interval_json(mm_dist)},
          {"diversity", interval_json(diversity)},
          {"multimodality", has_multimodality ? interval_json(multimodality) : Json()},
          {"plausibility",
           {{"foot_skate", interval_json(skate)},
            {"penetration", interval_json(penetration)},
            {"floating", interval_json(floating)},
            {"jerk", interval_json(jerk)},
            {"bone_deviation", interval_json(bone_deviation)},
            {"pfc", interval_json(pfc)}}},
          {"effort_mae",
           has_mae ? Json{{"peak", interval_json(mae_peak)}, {"collective", interval_json(mae_collective)}} : Json()}};
}

Json StandardEval::to_json() const {
  Json out_rows = Json::array();
  for (const auto& r : rows) out_rows.push_back(r.to_json());
  return {{"run", run},
          {"evaluator", evaluator},
          {"split", split},
          {"requests", requests},
          {"clips", clips},
          {"skipped", skipped},
          {"repeats", repeats},
          {"seeds", seeds},
          {"steps", steps},
          {"mm_captions", mm_captions},
          {"mm_samples", mm_samples},
          {"r_precision_batch", r_precision_batch},
          {"r_precision_batches", r_precision_batches},
          {"retrieval",
           {{"labelled", retrieval.labelled},
            {"content_pct", json_number(retrieval.content_pct)},
            {"style_pct", json_number(retrieval.style_pct)},
            {"both_pct", json_number(retrieval.both_pct)},
            {"candidates", retrieval.candidates}}},
          {"floor", floor ? floor->to_json() : Json()},
          {"rows", out_rows}};
}

Json RealFloor::to_json() const {
  return {{"source", source}, {"draws", draws}, {"sample", sample}, {"pool", pool}, {"row", row.to_json()}};
}

std::string StandardEval::to_text() const {
  std::ostringstream os;
  os << "standard evaluation of " << run << " (evaluator " << evaluator << ") on " << clips << " clip(s) of " << split
     << ", " << repeats << " repeat(s), " << seeds << " sampling seed(s), requests: " << requests << "; R-precision in "
     << r_precision_batches << " batch(es) of " << r_precision_batch << " distinct captions (chance top-1 "
     << fixed(1.0 / std::max(1, r_precision_batch), 3) << ")\n";
  if (retrieval.labelled)
    os << "evaluator on the real clips: nearest of " << retrieval.candidates << " captions has the motion's content "
       << fixed(retrieval.content_pct, 1) << " %, style " << fixed(retrieval.style_pct, 1) << " %, both "
       << fixed(retrieval.both_pct, 1) << " %\n";
  for (const auto& r : rows)
    if (r.has_fid_resampled)
      os << "FID of a bootstrap resample of the " << r.name << " set against it: " << pm(r.fid_resampled, 3)
         << " (resampling noise alone at this size, about 63 % shared clips: not a floor)\n";
  os << quality_rows_text(rows, floor ? &*floor : nullptr);
  return os.str();
}

namespace {
using Cells = std::vector<std::vector<std::string>>;
EFFORT_PROTOCOL((ProtocolInfo{
    "standard",
    true,
    {"evaluator", "limit"},
    {ReportColumns{"quality",
                   10,
                   {"motions", "FID", "FID_k", "top-3", "MM-Dist", "MultiModality", "skating", "PFC", "jerk",
                    "MAE peak", "MAE coll."},
                   [](const Json& st) {
                     if (!st.is_object() || !st.contains("rows") || !st["rows"].is_array())
                       return Cells{std::vector<std::string>(11, "-")};
                     Cells out;
                     for (const auto& row : st["rows"]) {
                       const std::string fid = report_number(row, {"fid", "mean"}, 3),
                                         half = report_number(row, {"fid", "half"}, 3);
                       out.push_back({json_text(row, "name"), fid == "-" || half == "-" ? fid : fid + " +- " + half,
                                      report_number(row, {"fid_k", "mean"}, 2), report_number(row, {"top3", "mean"}, 3),
                                      report_number(row, {"mm_dist", "mean"}, 3),
                                      report_number(row, {"multimodality", "mean"}, 3),
                                      report_number(row, {"plausibility", "foot_skate", "mean"}, 4),
                                      report_number(row, {"plausibility", "pfc", "mean"}, 2),
                                      report_number(row, {"plausibility", "jerk", "mean"}, 1),
                                      report_number(row, {"effort_mae", "peak", "mean"}, 4),
                                      report_number(row, {"effort_mae", "collective", "mean"}, 3)});
                     }
                     return out;
                   }}}}));
}  // namespace

}  // namespace effort
