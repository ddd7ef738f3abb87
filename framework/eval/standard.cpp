#include "framework/eval/standard.h"

#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/eval/protocol_registry.h"

namespace effort {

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
    c.features = it.features;
    c.features.shape[0] = static_cast<size_t>(frames);
    c.features.data.resize(static_cast<size_t>(frames) * c.features.shape[1]);
    for (const auto& cap : it.captions) c.captions.push_back(cap.text);
    c.caption = c.captions[out.size() % c.captions.size()];
    if (auto l = labels.find(it.id); l != labels.end()) c.content = l->second.content, c.style = l->second.style;
    out.push_back(std::move(c));
  }
  std::vector<std::vector<std::string>> captions;
  for (const auto& c : out) captions.push_back(c.captions);
  const auto groups = shared_caption_groups(captions);
  for (size_t i = 0; i < out.size(); ++i) out[i].key = out[groups[i]].id;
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

QualityRow score_quality(const QualitySet& set, const Gaussian& real, const std::vector<std::string>& keys,
                         const QualityOptions& o) {
  QualityRow row;
  row.name = set.name;
  row.effort_term = set.effort_term;
  row.repeats = static_cast<int>(set.motions.size());
  if (set.texts.size() != set.motions.size() || set.plausibility.size() != set.motions.size())
    throw Error(ErrorCode::kInternal, "standard", set.name + ": repeats of motions, texts and plausibility differ");
  std::vector<double> fid, resampled, top[3], mm, div, multi, pl[5];
  for (size_t r = 0; r < set.motions.size(); ++r) {
    const Embeddings& m = set.motions[r];
    if (m.size() != keys.size() || set.texts[r].size() != keys.size())
      throw Error(
          ErrorCode::kInternal, "standard",
          set.name + ": " + std::to_string(m.size()) + " motions for " + std::to_string(keys.size()) + " clips");
    row.motions = static_cast<int>(m.size());
    const uint64_t seed = o.seed * 7919u + r;
    fid.push_back(frechet_distance(fit_gaussian(m), real));
    if (set.resample_fid) {
      std::mt19937_64 rng(seed);
      Embeddings drawn;
      for (size_t i = 0; i < m.size(); ++i) drawn.push_back(m[rng() % m.size()]);
      resampled.push_back(frechet_distance(fit_gaussian(drawn), real));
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
    Plausibility p = mean_plausibility(set.plausibility[r]);
    const double v[5] = {p.foot_skate, p.penetration, p.floating, p.jerk, p.bone_deviation};
    for (int k = 0; k < 5; ++k) pl[k].push_back(v[k]);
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
  row.has_mae = !set.mae_peak.empty();
  row.mae_peak = over_seeds(set.mae_peak);
  row.mae_collective = over_seeds(set.mae_collective);
  return row;
}

namespace {

Json interval_json(const Interval& i) { return {{"mean", json_number(i.mean)}, {"half", json_number(i.half)}}; }

std::string pm(const Interval& i, int digits) { return fixed(i.mean, digits) + " +- " + fixed(i.half, digits); }

}  // namespace

Json QualityRow::to_json() const {
  return {{"name", name},
          {"effort_term", effort_term},
          {"motions", motions},
          {"repeats", repeats},
          {"fid", interval_json(fid)},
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
            {"bone_deviation", interval_json(bone_deviation)}}},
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
          {"rows", out_rows}};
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
         << " (resampling noise alone at this size; generated sets are not resampled)\n";
  char line[512];
  std::snprintf(line, sizeof line, "%-34s %-16s %-16s %-16s %-16s %-16s %-16s\n", "motions", "FID", "R-prec. top-1",
                "top-3", "MM-Dist", "Diversity", "MultiModality");
  os << line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%-34s %-16s %-16s %-16s %-16s %-16s %-16s\n", r.name.c_str(),
                  pm(r.fid, 3).c_str(), pm(r.top1, 3).c_str(), pm(r.top3, 3).c_str(), pm(r.mm_dist, 3).c_str(),
                  pm(r.diversity, 3).c_str(), r.has_multimodality ? pm(r.multimodality, 3).c_str() : "-");
    os << line;
  }
  std::snprintf(line, sizeof line, "%-34s %-14s %-14s %-14s %-14s %-14s %-22s\n", "motions", "skate m/frame",
                "penetr. m", "floating m", "jerk m/s^3", "bone dev. m", "effort MAE peak / coll.");
  os << line;
  for (const auto& r : rows) {
    std::string mae = r.has_mae ? fixed(r.mae_peak.mean, 4) + " / " + fixed(r.mae_collective.mean, 3) : "-";
    std::snprintf(line, sizeof line, "%-34s %-14s %-14s %-14s %-14s %-14s %-22s\n", r.name.c_str(),
                  fixed(r.skate.mean, 4).c_str(), fixed(r.penetration.mean, 4).c_str(),
                  fixed(r.floating.mean, 4).c_str(), fixed(r.jerk.mean, 1).c_str(),
                  fixed(r.bone_deviation.mean, 4).c_str(), mae.c_str());
    os << line;
  }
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
                   {"motions", "FID", "top-3", "MM-Dist", "Diversity", "MultiModality", "skating", "jerk", "MAE peak",
                    "MAE coll."},
                   [](const Json& st) {
                     if (!st.is_object() || !st.contains("rows") || !st["rows"].is_array())
                       return Cells{std::vector<std::string>(10, "-")};
                     Cells out;
                     for (const auto& row : st["rows"]) {
                       const std::string fid = report_number(row, {"fid", "mean"}, 3);
                       out.push_back({json_text(row, "name"),
                                      fid == "-" ? fid : fid + " +- " + report_number(row, {"fid", "half"}, 3),
                                      report_number(row, {"top3", "mean"}, 3),
                                      report_number(row, {"mm_dist", "mean"}, 3),
                                      report_number(row, {"diversity", "mean"}, 3),
                                      report_number(row, {"multimodality", "mean"}, 3),
                                      report_number(row, {"plausibility", "foot_skate", "mean"}, 4),
                                      report_number(row, {"plausibility", "jerk", "mean"}, 1),
                                      report_number(row, {"effort_mae", "peak", "mean"}, 4),
                                      report_number(row, {"effort_mae", "collective", "mean"}, 3)});
                     }
                     return out;
                   }}}}));
}  // namespace

}  // namespace effort
