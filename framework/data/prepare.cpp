#include "framework/data/prepare.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <mutex>
#include <sstream>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/data/clip_source.h"
#include "framework/data/splits.h"
#include "framework/motion/bvh.h"
#include "framework/motion/humanml3d.h"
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

namespace {

/// One written motion (a window of a clip or of one of its speed variants).
struct Motion {
  std::string id, variant;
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

struct Variant {
  const char* prefix;
  int fast, slow;
};
const Variant kVariants[] = {{"", 0, 0}, {"F1_", 1, 0}, {"F2_", 2, 0}, {"S1_", 0, 1}, {"S2_", 0, 2}};

class Preparer {
 public:
  explicit Preparer(const PrepareOptions& o)
      : opt_(o), sk_(SkeletonDef::builtin(o.skeleton)), grouping_(sk_.grouping(o.grouping)) {
    preset_yaml_ = preset_yaml(o.preset, &preset_source_);
  }

  ClipResult process(const ClipFile& file) const {
    ClipResult r;
    r.clip = fs::path(file.name).stem().string();
    r.labels = labels_from_name(file.name);
    Joints joints;
    try {
      Bvh bvh = parse_bvh(file.text, file.origin + ":" + file.name);
      joints = RetargetMap::resolve(preset_yaml_, preset_source_, sk_, bvh).apply(bvh.forward_kinematics());
      joints = resample(joints, bvh.fps(), opt_.fps);
    } catch (const Error& e) {
      bool mapping = std::string(e.what()).find("preset") != std::string::npos;
      r.skip_reason = mapping ? "BVH skeleton does not match the preset" : "malformed BVH";
      r.skip_detail = e.what();
      return r;
    }
    if (joints.frames - 1 < opt_.min_frames) {
      r.skip_reason = "shorter than " + std::to_string(opt_.min_frames) + " frames at " + fmt_fps() + " fps";
      r.skip_detail = file.name + ": " + std::to_string(joints.frames - 1) + " frames";
      return r;
    }
    r.sum.assign(hml::kFeatureDim, 0.0);
    r.sumsq.assign(hml::kFeatureDim, 0.0);
    auto captions = captions_for_labels(r.labels.content, r.labels.style);
    for (const auto& v : kVariants) {
      if (!opt_.augment && (v.fast || v.slow)) continue;
      Joints src = v.fast ? speed_up(joints, v.fast) : v.slow ? slow_down(joints, v.slow) : joints;
      int n_feat = src.frames - 1;
      if (n_feat < opt_.min_frames) {
        r.variant_skips["augmented variant shorter than " + std::to_string(opt_.min_frames) + " frames"]++;
        continue;
      }
      std::vector<int> starts;
      for (int s = 0; s + opt_.min_frames + 1 <= src.frames; s += opt_.max_frames) starts.push_back(s);
      for (size_t w = 0; w < starts.size(); ++w) {
        int s = starts[w];
        int e = std::min(s + opt_.max_frames + 1, src.frames);
        Motion m;
        m.variant = v.prefix;
        m.window = static_cast<int>(w);
        m.start = s;
        m.id = std::string(v.prefix) + r.clip + (starts.size() > 1 ? "_w" + std::to_string(w) : "");
        hml::Features f = hml::extract_features(src.slice(s, e), sk_);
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
      t.regions.push_back({it->first.as<std::string>(), it->second["peak"].as<double>(), it->second["collective"].as<double>()});
  } catch (const YAML::Exception& e) {
    throw Error(ErrorCode::kInvalidArgument, path, "baseline effort table needs grouping, fps and regions: {name: {peak, collective}}");
  }
  return t;
}

std::string PrepareSummary::to_text() const {
  std::ostringstream os;
  char buf[256];
  std::snprintf(buf, sizeof buf, "clips read %d, used %d; motions written %d (+%d augmented), %.1f minutes of original motion; %.1f s\n",
                clips_read, clips_used, motions_written, augmented_written, minutes, seconds);
  os << buf << "splits (original motions):";
  for (const auto& kv : split_counts) os << " " << kv.first << " " << kv.second;
  os << "\n";
  if (!skipped.empty()) {
    os << "skipped:\n";
    for (const auto& kv : skipped) os << "  " << kv.second << " x " << kv.first << "\n";
  }
  os << "baseline effort (train split, " << baseline.grouping << ", " << baseline.fps << " fps):\n" << baseline.to_text();
  return os.str();
}

PrepareSummary prepare_dataset(const PrepareOptions& opt) {
  auto t0 = std::chrono::steady_clock::now();
  if (opt.out.empty()) throw Error("data prepare: --out is required");
  if (opt.min_frames < 2 || opt.max_frames < opt.min_frames)
    throw Error("data prepare: need 2 <= min_frames <= max_frames, got " + std::to_string(opt.min_frames) + ", " + std::to_string(opt.max_frames));
  Preparer prep(opt);
  for (const char* d : {"new_joints", "new_joint_vecs", "texts"}) {
    std::error_code ec;
    fs::create_directories(opt.out + "/" + d, ec);
    if (ec) throw Error(ErrorCode::kIo, opt.out + "/" + d, "cannot create folder: " + ec.message());
  }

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
      for (int i = 0; i < hml::kFeatureDim; ++i) { sum[i] += r.sum[i]; sumsq[i] += r.sumsq[i]; }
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
      } else {
        ++s.augmented_written;
      }
      char buf[64];
      index << m.id << "," << r.clip << "," << r.labels.dataset << "," << r.labels.content << "," << r.labels.style << ","
            << r.labels.take << "," << (original ? "none" : m.variant.substr(0, 2)) << "," << m.window << "," << m.start << ","
            << m.frames << "," << sp;
      for (const auto& reg : m.effort.regions) {
        std::snprintf(buf, sizeof buf, ",%.6f,%.6f", reg.peak, reg.collective);
        index << buf;
      }
      index << "\n";
    }
  }
  if (s.clips_used == 0) throw Error(ErrorCode::kInvalidArgument, opt.source, "no usable clips (all were skipped)");
  if (base_n == 0 || rows == 0) throw Error(ErrorCode::kInvalidArgument, opt.source, "the training split is empty");
  for (auto& reg : base.regions) { reg.peak /= base_n; reg.collective /= base_n; }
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
  write_npy(opt.out + "/Mean.npy", mean);
  write_npy(opt.out + "/Std.npy", stdv);

  for (const char* sp : {"train", "val", "test", "all"}) {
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

  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace effort
