#include "framework/data/prepare.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/fault_point.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/data/clip_source.h"
#include "framework/data/splits.h"
#include "framework/motion/bvh.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/region_hold.h"
#include "framework/motion/region_warp.h"
#include "framework/motion/retarget.h"
#include "framework/motion/speed_augment.h"

namespace fs = std::filesystem;

namespace effort {

ClipLabels labels_from_name(const std::string& file_name) {
  std::string stem = fs::path(file_name).stem().string();
  auto parts = split(stem, '_');
  ClipLabels l;
  if (parts.size() == 4) {
    l = {parts[0], parts[1], parts[2], parts[3]};
  } else {
    l = {"", stem, "normal", "001"};
  }
  return l;
}

std::map<std::string, ClipLabels> read_index_labels(const std::string& root) {
  std::map<std::string, ClipLabels> out;
  const std::string path = root + "/index.csv";
  std::error_code ec;
  if (!fs::exists(path, ec)) return out;
  std::istringstream in(read_file(path));
  std::string line;
  std::getline(in, line);
  const auto head = split(trim(line), ',');
  auto column = [&](const std::string& name) {
    auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end())
      throw Error(ErrorCode::kInvalidArgument, path + ":1", "index.csv has no '" + name + "' column");
    return static_cast<size_t>(it - head.begin());
  };
  const size_t id = column("id"), dataset = column("dataset"), content = column("content"), style = column("style"),
               take = column("take");
  const size_t need = std::max({id, dataset, content, style, take}) + 1;
  for (int n = 2; std::getline(in, line); ++n) {
    if (trim(line).empty()) continue;
    const auto f = split(trim(line), ',');
    if (f.size() < need)
      throw Error(ErrorCode::kInvalidArgument, path + ":" + std::to_string(n),
                  "expected " + std::to_string(head.size()) + " columns, got " + std::to_string(f.size()));
    out[f[id]] = {f[dataset], f[content], f[style], f[take]};
  }
  return out;
}

bool is_speed_variant_id(const std::string& id) {
  return starts_with(id, "F1_") || starts_with(id, "F2_") || starts_with(id, "S1_") || starts_with(id, "S2_");
}

bool is_still_copy_id(const std::string& id) { return starts_with(id, "Z1_") || starts_with(id, "Z2_"); }

bool is_region_warp_id(const std::string& id) { return starts_with(id, "W1_") || starts_with(id, "W2_"); }

bool is_augmented_copy_id(const std::string& id) {
  return is_speed_variant_id(id) || is_still_copy_id(id) || is_region_warp_id(id);
}

namespace {

/// One written motion (a window of a clip or of one of its speed variants).
struct Motion {
  std::string id, variant,
      augment;  // augment: "none", "F1".."S2", "still:REGION+REGION" or "warp:REGION*1.6+REGION*0.6"
  int window = 0, start = 0, frames = 0;
  EffortTable effort;
};

/// Everything produced from one source clip.
struct ClipResult {
  std::string clip;  // file stem
  ClipLabels labels;
  std::vector<Motion> motions;
  std::vector<double> sum, sumsq;  // feature sums over all of the clip's motions (for Mean/Std)
  long rows = 0;
  std::string skip_reason, skip_detail;
  std::map<std::string, int> variant_skips;
};

/// One copy of a clip to write: the original, a speed variant or a held-still copy.
struct Source {
  std::string prefix, augment;
  Joints joints;
};

struct Variant {
  const char* prefix;
  int fast, slow;
};
/// A held-still copy is kept only if each held region moves at most this fraction of the original.
constexpr double kStillerThan = 0.8;
/// A region-warped copy is kept only if its feet slide at most this much more than the original's
/// over the same frames (relative, plus metres per frame), and no bone leaves its length range by
/// more than kBoneSlack metres.
constexpr double kSkateRatio = 1.25, kSkateSlack = 0.001, kBoneSlack = 0.005;
/// The pace of a warped region: a factor in [kMinWarp, kMaxWarp], faster or slower at random.
constexpr double kMinWarp = 1.3, kMaxWarp = 2.0;

const Variant kVariants[] = {{"", 0, 0}, {"F1_", 1, 0}, {"F2_", 2, 0}, {"S1_", 0, 1}, {"S2_", 0, 2}};

class Preparer {
 public:
  explicit Preparer(const PrepareOptions& o)
      : opt_(o),
        sk_(SkeletonDef::builtin(o.skeleton)),
        grouping_(o.grouping.empty() ? sk_.effort_regions() : sk_.grouping(o.grouping)) {
    preset_yaml_ = preset_yaml(o.preset, &preset_source_);
    still_ = region_indices(o.still_regions, "--still-regions");
    if (o.augment && o.warp_copies > 0) warp_ = region_indices(o.warp_regions, "--warp-regions");
  }

  ClipResult process(const ClipFile& file) const {
    ClipResult r;
    r.clip = fs::path(file.name).stem().string();
    r.labels = labels_from_name(file.name);
    std::vector<Source> sources;
    try {
      Bvh bvh = parse_bvh(file.text, file.origin + ":" + file.name);
      RetargetMap map = RetargetMap::resolve(preset_yaml_, preset_source_, sk_, bvh);
      auto to_joints = [&](const Bvh& b) { return resample(map.apply(b.forward_kinematics()), bvh.fps(), opt_.fps); };
      Joints joints = to_joints(bvh);
      if (joints.frames - 1 < opt_.min_frames) {
        r.skip_reason = "shorter than " + std::to_string(opt_.min_frames) + " frames at " + fmt_fps() + " fps";
        r.skip_detail = file.name + ": " + std::to_string(joints.frames - 1) + " frames";
        return r;
      }
      for (const auto& v : kVariants) {
        if (!opt_.augment && (v.fast || v.slow)) continue;
        Joints src = v.fast ? speed_up(joints, v.fast) : v.slow ? slow_down(joints, v.slow) : joints;
        std::string prefix = v.prefix;
        sources.push_back({prefix, prefix.empty() ? "none" : prefix.substr(0, 2), std::move(src)});
      }
      if (opt_.augment) {
        auto owners = bvh_region_owners(bvh, map, grouping_);
        auto sets = still_sets(r.clip);
        EffortTable moving = compute_effort(joints, grouping_);
        for (size_t k = 0; k < sets.size(); ++k) {
          Joints held = to_joints(hold_regions_still(bvh, owners, sets[k]));
          // An arm held while the body walks or bows still rides along: where that leaves as much
          // displacement as the real arm had, the copy would pair "less effort" with no less motion.
          EffortTable e = compute_effort(held, grouping_);
          bool stiller = true;
          for (int g : sets[k])
            stiller = stiller && e.regions[g].collective <= kStillerThan * moving.regions[g].collective;
          if (!stiller) {
            r.variant_skips["held-still copy with more than " + std::to_string(static_cast<int>(kStillerThan * 100)) +
                            "% of the original's displacement"]++;
            continue;
          }
          std::string what;
          for (int g : sets[k]) what += (what.empty() ? "" : "+") + grouping_.group_names[g];
          sources.push_back({"Z" + std::to_string(k + 1) + "_", "still:" + what, std::move(held)});
        }
        auto warps = warp_sets(r.clip);
        for (size_t k = 0; k < warps.size(); ++k) {
          Joints warped = to_joints(warp_regions(bvh, owners, warps[k]));
          Joints same = joints.slice(0, std::min(joints.frames, warped.frames));
          const double skate = foot_skate(warped, sk_), skate0 = foot_skate(same, sk_),
                       bones = bone_length_excess(warped, joints, sk_);
          log::debug("region-warped copy ", k + 1, " of ", r.clip, ": foot skate ", skate, " m/frame (original ",
                     skate0, "), bone length excess ", bones, " m");
          if (!(skate <= kSkateRatio * skate0 + kSkateSlack)) {
            r.variant_skips["region-warped copy whose feet slide more than the original's"]++;
            continue;
          }
          if (!(bones <= kBoneSlack)) {
            r.variant_skips["region-warped copy whose bones change length"]++;
            continue;
          }
          std::string what;
          char buf[48];
          for (size_t g = 0; g < warps[k].size(); ++g)
            if (warps[k][g] != 1) {
              std::snprintf(buf, sizeof buf, "*%.2f", warps[k][g]);
              what += (what.empty() ? "" : "+") + grouping_.group_names[g] + buf;
            }
          sources.push_back({"W" + std::to_string(k + 1) + "_", "warp:" + what, std::move(warped)});
        }
      }
    } catch (const Error& e) {
      bool mapping = std::string(e.what()).find("preset") != std::string::npos;
      r.skip_reason = mapping ? "BVH skeleton does not match the preset" : "malformed BVH";
      r.skip_detail = e.what();
      return r;
    }
    r.sum.assign(hml::kFeatureDim, 0.0);
    r.sumsq.assign(hml::kFeatureDim, 0.0);
    auto captions = captions_for_labels(r.labels.content, r.labels.style);
    for (const auto& src : sources) {
      int n_feat = src.joints.frames - 1;
      if (n_feat < opt_.min_frames) {
        r.variant_skips["augmented variant shorter than " + std::to_string(opt_.min_frames) + " frames"]++;
        continue;
      }
      std::vector<int> starts;
      for (int s = 0; s + opt_.min_frames + 1 <= src.joints.frames; s += opt_.max_frames) starts.push_back(s);
      for (size_t w = 0; w < starts.size(); ++w) {
        int s = starts[w];
        int e = std::min(s + opt_.max_frames + 1, src.joints.frames);
        Motion m;
        m.variant = src.prefix;
        m.augment = src.augment;
        m.window = static_cast<int>(w);
        m.start = s;
        m.id = src.prefix + r.clip + (starts.size() > 1 ? "_w" + std::to_string(w) : "");
        hml::Features f = hml::extract_features(src.joints.slice(s, e), sk_);
        Joints rec = hml::recover_from_ric(f.features, sk_.num_joints());
        m.frames = rec.frames;
        m.effort = compute_effort(rec, grouping_, static_cast<int>(opt_.fps));
        for (size_t i = 0; i < f.features.data.size(); ++i) {
          double x = f.features.data[i];
          r.sum[i % hml::kFeatureDim] += x;
          r.sumsq[i % hml::kFeatureDim] += x * x;
        }
        r.rows += static_cast<long>(f.features.shape[0]);
        write_npy(opt_.out + "/new_joint_vecs/" + m.id + ".npy", f.features);
        write_npy(opt_.out + "/new_joints/" + m.id + ".npy", to_array(rec));
        std::string text;
        for (const auto& c : captions) text += c.line() + "\n";
        write_file_atomic(opt_.out + "/texts/" + m.id + ".txt", text);
        r.motions.push_back(std::move(m));
      }
    }
    return r;
  }

  /// The region sets held still in a clip's copies: the first copy holds one region drawn from the
  /// clip's name and the seed (so every run and thread order writes the same data), the second all
  /// of them, so the model sees both "this arm still" and "everything but the body still".
  std::vector<std::vector<int>> still_sets(const std::string& clip) const {
    std::vector<std::vector<int>> sets;
    const int n = static_cast<int>(still_.size());
    if (n == 0 || opt_.still_copies == 0) return sets;
    std::seed_seq seq(clip.begin(), clip.end());
    std::mt19937_64 rng(seq);
    rng.discard(opt_.seed % 1024);
    sets.push_back({still_[rng() % n]});
    if (opt_.still_copies >= 2 && n >= 2) sets.push_back(still_);
    return sets;
  }

  /// The per-region paces of a clip's warped copies (1 = unchanged), drawn like `still_sets`: the
  /// first copy changes one region's pace, the second speeds one region up and slows another down,
  /// so the model sees regions move apart in both directions.
  std::vector<std::vector<double>> warp_sets(const std::string& clip) const {
    std::vector<std::vector<double>> sets;
    const int n = static_cast<int>(warp_.size());
    if (n == 0 || opt_.warp_copies == 0) return sets;
    std::string key = "warp:" + clip;
    std::seed_seq seq(key.begin(), key.end());
    std::mt19937_64 rng(seq);
    rng.discard(opt_.seed % 1024);
    // libstdc++'s distribution (the one of Debian's toolchain): the data in the README's runs came from it.
    std::uniform_real_distribution<double> log_pace(std::log(kMinWarp), std::log(kMaxWarp));
    auto pace = [&](bool faster) {
      double s = std::exp(log_pace(rng));
      return faster ? s : 1 / s;
    };
    const size_t regions = grouping_.group_names.size();
    std::vector<double> one(regions, 1.0);
    const int g = warp_[rng() % n];
    one[g] = pace(rng() % 2 == 0);
    sets.push_back(one);
    if (opt_.warp_copies >= 2 && n >= 2) {
      std::vector<double> two(regions, 1.0);
      const int a = static_cast<int>(rng() % n);
      const int b = (a + 1 + static_cast<int>(rng() % (n - 1))) % n;
      two[warp_[a]] = pace(true);
      two[warp_[b]] = pace(false);
      sets.push_back(two);
    }
    return sets;
  }

  /// Region names -> indices into the grouping, each once, in the order given.
  std::vector<int> region_indices(const std::vector<std::string>& names, const std::string& flag) const {
    std::vector<int> out;
    for (const auto& name : names) {
      auto it = std::find(grouping_.group_names.begin(), grouping_.group_names.end(), name);
      if (it == grouping_.group_names.end())
        throw Error(ErrorCode::kInvalidArgument, "data prepare",
                    flag + ": no region '" + name + "' in grouping '" + grouping_.name + "'" +
                        did_you_mean(name, grouping_.group_names));
      const int k = static_cast<int>(it - grouping_.group_names.begin());
      if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
    }
    return out;
  }

  std::string fmt_fps() const {
    char b[32];
    std::snprintf(b, sizeof b, "%g", opt_.fps);
    return b;
  }

  const Grouping& grouping() const { return grouping_; }

 private:
  const PrepareOptions& opt_;
  const SkeletonDef& sk_;
  const Grouping& grouping_;
  std::string preset_yaml_, preset_source_;
  std::vector<int> still_;  // regions that held-still copies draw from
  std::vector<int> warp_;   // regions that region-warped copies draw from
};

std::string baseline_yaml(const EffortTable& t, int clips) {
  std::ostringstream os;
  os << "# Baseline effort (paper Table I analogue): mean peak and collective positional change per\n"
     << "# region over the training split's original (non-augmented) motions. Metres per frame at\n"
     << "# " << t.fps << " fps (peak) and metres (collective).\n";
  os << "grouping: " << t.grouping << "\nfps: " << t.fps << "\nmotions: " << clips << "\nregions:\n";
  char buf[160];
  for (const auto& r : t.regions) {
    std::snprintf(buf, sizeof buf, "  %s: {peak: %.6f, collective: %.6f}\n", r.name.c_str(), r.peak, r.collective);
    os << buf;
  }
  return os.str();
}

}  // namespace

EffortTable read_baseline_effort(const std::string& path) {
  YAML::Node n;
  try {
    n = YAML::Load(read_file(path));
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, path, std::string("malformed baseline effort table: ") + e.what());
  }
  EffortTable t;
  try {
    t.grouping = n["grouping"].as<std::string>();
    t.fps = n["fps"].as<int>();
    for (auto it = n["regions"].begin(); it != n["regions"].end(); ++it)
      t.regions.push_back(
          {it->first.as<std::string>(), it->second["peak"].as<double>(), it->second["collective"].as<double>()});
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, path,
                "baseline effort table needs grouping, fps and regions: {name: {peak, collective}}");
  }
  return t;
}

std::string PrepareSummary::to_text() const {
  std::ostringstream os;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "clips read %d, used %d; motions written %d (+%d augmented, +%d held still, +%d region-warped), %.1f "
                "minutes of original motion; %.1f s\n",
                clips_read, clips_used, motions_written, augmented_written, still_written, warped_written, minutes,
                seconds);
  os << buf << "splits (original motions):";
  for (const auto& kv : split_counts) os << " " << kv.first << " " << kv.second;
  os << "\n";
  if (!skipped.empty()) {
    os << "skipped:\n";
    for (const auto& kv : skipped) os << "  " << kv.second << " x " << kv.first << "\n";
  }
  os << "baseline effort (train split, " << baseline.grouping << ", " << baseline.fps << " fps):\n"
     << baseline.to_text();
  return os.str();
}

std::vector<std::string> compositional_pairs(const std::map<std::string, ClipLabels>& clips,
                                             const std::map<std::string, std::string>& split_of, double share,
                                             uint64_t seed) {
  // Pairs as "dataset/content/style" with their clip counts, and how many pairs each content
  // and style occurs in.
  std::map<std::string, int> pairs_of_content, pairs_of_style, clips_of_pair;
  // Training clips per pair, content and style: a held-out pair's content and style must keep some.
  std::map<std::string, int> train_of_pair, train_of_content, train_of_style;
  for (const auto& [clip, l] : clips) {
    const std::string pair = l.dataset + "/" + l.content + "/" + l.style;
    if (clips_of_pair[pair]++ == 0)
      ++pairs_of_content[l.dataset + "/" + l.content], ++pairs_of_style[l.dataset + "/" + l.style];
    auto sp = split_of.find(clip);
    if (sp != split_of.end() && sp->second == "train")
      ++train_of_pair[pair], ++train_of_content[l.dataset + "/" + l.content],
          ++train_of_style[l.dataset + "/" + l.style];
  }
  const int budget = static_cast<int>(share * static_cast<double>(clips.size()));
  std::vector<std::string> order;
  for (const auto& kv : clips_of_pair) order.push_back(kv.first);
  std::mt19937_64 rng(seed * 6364136223846793005ull + 1442695040888963407ull);
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
  std::map<std::string, int> taken_content, taken_style;
  std::vector<std::string> out;
  int taken = 0;
  for (const auto& p : order) {
    const auto parts = split(p, '/');
    const std::string content = parts[0] + "/" + parts[1], style = parts[0] + "/" + parts[2];
    if (pairs_of_content[content] < 3 || pairs_of_style[style] < 3) continue;
    if (taken_content[content] >= 2 || taken_style[style] >= 2) continue;
    if (taken + clips_of_pair[p] > budget) continue;
    if (train_of_content[content] - train_of_pair[p] < 1 || train_of_style[style] - train_of_pair[p] < 1) continue;
    train_of_content[content] -= train_of_pair[p], train_of_style[style] -= train_of_pair[p];
    ++taken_content[content], ++taken_style[style];
    taken += clips_of_pair[p];
    out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

PrepareSummary prepare_dataset(const PrepareOptions& opt) {
  auto t0 = std::chrono::steady_clock::now();
  if (opt.out.empty()) throw Error("data prepare: --out is required");
  if (opt.min_frames < 2 || opt.max_frames < opt.min_frames)
    throw Error("data prepare: need 2 <= min_frames <= max_frames, got " + std::to_string(opt.min_frames) + ", " +
                std::to_string(opt.max_frames));
  if (opt.still_copies < 0 || opt.still_copies > 2)
    throw Error(ErrorCode::kInvalidArgument, "data prepare",
                "--still-copies must be 0, 1 or 2, got " + std::to_string(opt.still_copies));
  if (opt.warp_copies < 0 || opt.warp_copies > 2)
    throw Error(ErrorCode::kInvalidArgument, "data prepare",
                "--warp-copies must be 0, 1 or 2, got " + std::to_string(opt.warp_copies));
  Preparer prep(opt);
  for (const char* d : {"new_joints", "new_joint_vecs", "texts"}) {
    std::error_code ec;
    fs::create_directories(opt.out + "/" + d, ec);
    if (ec) throw Error(ErrorCode::kIo, opt.out + "/" + d, "cannot create folder: " + ec.message());
  }
  // Clips are written first and the splits and statistics last: until the end, the folder says
  // it is being prepared, so that a prepare stopped midway (over an old folder too) is refused
  // by training instead of mixing new clips with old statistics.
  write_file_atomic(opt.out + "/" + kPreparingMarker,
                    "effort data prepare is writing this folder (or stopped before it finished): re-run it\n");

  std::vector<ClipResult> results;
  std::vector<ClipFile> batch;
  Progress progress("prepare", 100, "%");
  double frac = 0;
  auto flush = [&] {
    std::vector<ClipResult> out(batch.size());
    std::vector<std::thread> pool;
    int n_threads = std::max(1, std::min<int>(opt.threads, static_cast<int>(batch.size())));
    std::atomic<size_t> next{0};
    std::mutex err_m;
    std::string err;
    for (int t = 0; t < n_threads; ++t)
      pool.emplace_back([&] {
        for (size_t i; (i = next++) < batch.size();) {
          try {
            out[i] = prep.process(batch[i]);
          } catch (const std::exception& e) {
            std::lock_guard<std::mutex> l(err_m);
            err = e.what();
          }
        }
      });
    for (auto& th : pool) th.join();
    if (!err.empty()) throw Error(ErrorCode::kIo, "", "data prepare failed: " + err);
    for (auto& r : out) results.push_back(std::move(r));
    batch.clear();
    fault_point("prepare.mid_clips");
    progress.set(static_cast<long>(frac * 100), std::to_string(results.size()) + " clips");
  };
  std::vector<std::string> licences = for_each_clip(
      opt.source,
      [&](ClipFile&& f) {
        batch.push_back(std::move(f));
        if (batch.size() >= 32) flush();
      },
      [&](double done, double total) { frac = total > 0 ? done / total : 0; });
  frac = 1;
  flush();
  progress.finish(std::to_string(results.size()) + " clips");

  // Splits by source clip, stratified by content label.
  std::map<std::string, std::string> stratum;
  for (const auto& r : results)
    if (r.skip_reason.empty() && !r.motions.empty()) stratum[r.clip] = r.labels.dataset + "/" + r.labels.content;
  auto split_of = stratified_split(stratum, SplitFractions{}, opt.seed);
  {
    std::map<std::string, ClipLabels> labels_of;
    for (const auto& r : results)
      if (r.skip_reason.empty() && !r.motions.empty()) labels_of[r.clip] = r.labels;
    for (const auto& pair : compositional_pairs(labels_of, split_of, opt.compositional_share, opt.seed))
      for (const auto& [clip, l] : labels_of)
        if (l.dataset + "/" + l.content + "/" + l.style == pair) split_of[clip] = "comp";
  }

  PrepareSummary s;
  s.clips_read = static_cast<int>(results.size());
  std::map<std::string, std::vector<std::string>> lists;
  std::vector<double> sum(hml::kFeatureDim, 0.0), sumsq(hml::kFeatureDim, 0.0);
  long rows = 0;
  const Grouping& g = prep.grouping();
  EffortTable base;
  base.grouping = g.name;
  base.fps = static_cast<int>(opt.fps);
  for (const auto& name : g.group_names) base.regions.push_back({name, 0, 0});
  int base_n = 0;

  std::ostringstream index;
  index << "id,clip,dataset,content,style,take,augment,window,start,frames,split";
  for (const auto& name : g.group_names) index << "," << name << "_peak," << name << "_collective";
  index << "\n";
  for (const auto& r : results) {
    if (!r.skip_reason.empty()) {
      s.skipped[r.skip_reason]++;
      if (s.skipped_examples.size() < 20) s.skipped_examples.push_back(r.skip_detail);
      continue;
    }
    for (const auto& kv : r.variant_skips) s.skipped[kv.first] += kv.second;
    if (r.motions.empty()) continue;
    ++s.clips_used;
    const std::string& sp = split_of.at(r.clip);
    if (sp == "train") {
      for (int i = 0; i < hml::kFeatureDim; ++i) {
        sum[i] += r.sum[i];
        sumsq[i] += r.sumsq[i];
      }
      rows += r.rows;
    }
    for (const auto& m : r.motions) {
      lists[sp].push_back(m.id);
      lists["all"].push_back(m.id);
      bool original = m.variant.empty();
      if (original) {
        ++s.motions_written;
        s.minutes += m.frames / opt.fps / 60.0;
        s.split_counts[sp]++;
        if (sp == "train") {
          ++base_n;
          for (size_t k = 0; k < base.regions.size(); ++k) {
            base.regions[k].peak += m.effort.regions[k].peak;
            base.regions[k].collective += m.effort.regions[k].collective;
          }
        }
      } else if (is_still_copy_id(m.id)) {
        ++s.still_written;
      } else if (is_region_warp_id(m.id)) {
        ++s.warped_written;
      } else {
        ++s.augmented_written;
      }
      char buf[64];
      index << m.id << "," << r.clip << "," << r.labels.dataset << "," << r.labels.content << "," << r.labels.style
            << "," << r.labels.take << "," << m.augment << "," << m.window << "," << m.start << "," << m.frames << ","
            << sp;
      for (const auto& reg : m.effort.regions) {
        std::snprintf(buf, sizeof buf, ",%.6f,%.6f", reg.peak, reg.collective);
        index << buf;
      }
      index << "\n";
    }
  }
  if (s.clips_used == 0) throw Error(ErrorCode::kInvalidArgument, opt.source, "no usable clips (all were skipped)");
  if (base_n == 0 || rows == 0) throw Error(ErrorCode::kInvalidArgument, opt.source, "the training split is empty");
  for (auto& reg : base.regions) {
    reg.peak /= base_n;
    reg.collective /= base_n;
  }
  s.baseline = base;

  // Mean/Std as HumanML3D computes them: per feature, then Std averaged within each block.
  NdArray mean, stdv;
  mean.shape = stdv.shape = {static_cast<size_t>(hml::kFeatureDim)};
  mean.data.resize(hml::kFeatureDim);
  stdv.data.resize(hml::kFeatureDim);
  for (int i = 0; i < hml::kFeatureDim; ++i) {
    mean.data[i] = sum[i] / rows;
    stdv.data[i] = std::sqrt(std::max(0.0, sumsq[i] / rows - mean.data[i] * mean.data[i]));
  }
  hml::Layout L{22};
  int blocks[] = {0, 1, 3, 4, L.rot(), L.vel(), L.feet(), L.dim()};
  for (int b = 0; b + 1 < 8; ++b) {
    double m = 0;
    for (int i = blocks[b]; i < blocks[b + 1]; ++i) m += stdv.data[i];
    m /= (blocks[b + 1] - blocks[b]);
    // A block that never varies (e.g. foot contacts of a still dataset) must not divide by zero.
    if (m < 1e-8) m = 1.0;
    for (int i = blocks[b]; i < blocks[b + 1]; ++i) stdv.data[i] = m;
  }
  fault_point("prepare.before_stats");
  write_npy(opt.out + "/Mean.npy", mean);
  write_npy(opt.out + "/Std.npy", stdv);

  for (const char* sp : {"train", "val", "test", "comp", "all"}) {
    std::string text;
    for (const auto& id : lists[sp]) text += id + "\n";
    write_file_atomic(opt.out + "/" + sp + ".txt", text);
  }
  write_file_atomic(opt.out + "/index.csv", index.str());
  write_file_atomic(opt.out + "/baseline_effort.yaml", baseline_yaml(base, base_n));
  for (const auto& lic : licences) {
    std::error_code ec;
    fs::copy_file(lic, opt.out + "/" + fs::path(lic).filename().string(), fs::copy_options::overwrite_existing, ec);
  }
  std::ostringstream readme;
  readme << "# Derived motion data (HumanML3D layout)\n\n"
         << "Written by `effort data prepare` from `" << opt.source << "` with the `" << opt.preset << "` preset.\n"
         << "Source: Bandai Namco Research Motion Dataset (Kobayashi et al., \"Motion Capture Dataset for\n"
         << "Practical Use of AI-based Motion Editing and Stylization\", arXiv:2306.08861, 2023).\n"
         << "Licence: CC BY-NC 4.0 (see the LICENSE files beside this README): non-commercial use, with\n"
         << "attribution. This folder is derived data: do not commit it or redistribute it commercially.\n";
  write_file_atomic(opt.out + "/README.md", readme.str());
  std::error_code gone;
  fs::remove(opt.out + "/" + kPreparingMarker, gone);
  fsync_directory(opt.out);

  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace effort
