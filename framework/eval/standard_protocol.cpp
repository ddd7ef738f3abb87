#include "framework/eval/standard_protocol.h"

#include <cstdio>
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_command.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/registry.h"
#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/eval/evaluator_scoring.h"
#include "framework/eval/motion_folder.h"
#include "framework/eval/sampling_protocol.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"

namespace effort {

namespace {

/// The summed |measured - requested| of the named metrics of one motion, per metric (peak,
/// collective), and how many of each it names.
struct NamedError {
  double peak = 0, collective = 0;
  int peaks = 0, collectives = 0;
};

NamedError named_error(const SampleRequest& q, const SampleResult& r) {
  NamedError e;
  for (size_t g = 0; g < r.measured.regions.size() && g < q.effort.size(); ++g) {
    if (q.effort.regions[g].peak.named())
      e.peak += std::fabs(r.measured.regions[g].peak - r.requested.regions[g].peak), ++e.peaks;
    if (q.effort.regions[g].collective.named())
      e.collective += std::fabs(r.measured.regions[g].collective - r.requested.regions[g].collective), ++e.collectives;
  }
  return e;
}

}  // namespace

void check_floor_split(const std::string& split, const std::string& floor_split) {
  if (floor_split.empty()) return;
  if (floor_split == split || split == "all")
    throw Error(ErrorCode::kInvalidArgument, "--floor-split",
                "the floor must be drawn from a split apart from the scored one (" + split + "), got " + floor_split);
  if (floor_split == "all")
    log::warn("the floor split all holds the scored clips: it is not an independent sample (tiny data and tests only)");
  if (floor_split == "train")
    log::warn("the floor split train is what the evaluator was trained on: its embeddings of it are not independent");
}

StandardEval run_standard(RunSampler& sampler, EvaluatorRun& evaluator, const StandardOptions& o) {
  check_floor_split(o.split, o.floor_split);
  if (o.requests != "own-effort" && o.requests != "one-region" && o.requests != "caption")
    throw Error(ErrorCode::kInvalidArgument, "--requests",
                "'" + o.requests + "' is not one of: own-effort, one-region, caption");
  const int seeds = o.samples_per_request > 1 ? o.samples_per_request : o.seeds > 0 ? o.seeds : o.repeats;
  if (o.samples_per_request > 1 && o.seeds > 0 && o.seeds != o.samples_per_request)
    throw Error(ErrorCode::kInvalidArgument, "--samples-per-request",
                "pools that many sampling seeds into one set: give it or --seeds, not both");
  if (o.repeats < 1 || (o.samples_per_request <= 1 && seeds > o.repeats))
    throw Error(ErrorCode::kInvalidArgument, "--seeds",
                std::to_string(seeds) + " sampling seeds for " + std::to_string(o.repeats) +
                    " repeats: each repeat scores one seed's motions, so at most as many seeds as repeats");
  Config cfg = sampler.config();
  cfg.set("data.split", YAML::Node(o.split), Source{"eval standard"});
  cfg.set("data.augmented", YAML::Node(o.augmented), Source{"eval standard"});
  cfg.set("data.warped", YAML::Node(false), Source{"eval standard"});
  if (!o.data_root.empty()) cfg.set("data.root", YAML::Node(o.data_root), Source{"eval standard"});
  auto data = Registry<Dataset>::instance().create(ConfigNode(cfg, "data"));
  const RequestLimits& lim = sampler.limits();
  const int multiple = std::lcm(lim.frame_multiple, evaluator.frame_multiple());
  std::vector<ScoringClip> all = scoring_clips(*data, read_index_labels(cfg.at("data.root").as<std::string>()),
                                               multiple, lim.min_frames, lim.max_frames);
  std::vector<ScoringClip> picked;
  for (size_t i : evenly_spaced(all.size(), o.limit)) picked.push_back(std::move(all[i]));
  std::vector<double> terms = o.effort_terms;
  if (terms.empty())
    terms = o.requests == "caption" ? std::vector<double>{lim.default_effort_term} : std::vector<double>{0.0, 1.0};

  const auto& regions = sampler.normaliser().regions;
  const Grouping& grouping = sampler.regions();
  auto request = [&](const ScoringClip& clip, const EffortTable& own, size_t i, int seed, double term) {
    ProtocolOptions p;
    p.frames = clip.frames();
    p.steps = o.steps;
    p.effort_guidance = o.effort_guidance;
    p.effort_term = term;
    EffortRequest q = protocol_request(clip.caption, p, seed);
    if (o.requests == "own-effort") {
      for (const auto& r : own.regions) {
        RegionTarget t;
        t.peak = r.peak;
        t.collective = r.collective;
        q.regions.push_back({r.name, t});
      }
    } else if (o.requests == "one-region") {
      RegionTarget t;
      t.scale = (i / regions.size()) % 2 == 0 ? 1.3 : 0.7;
      q.regions.push_back({regions[i % regions.size()], t});
    }
    return resolve_request(q, lim, sampler.normaliser());
  };
  // The shared options are checked once, so that a bad one is an error rather than every clip
  // left out below.
  for (double w : terms) {
    ProtocolOptions p;
    p.steps = o.steps;
    p.frames = lim.default_frames;
    p.effort_guidance = o.effort_guidance;
    p.effort_term = w;
    resolve_request(protocol_request("options", p, 0), lim, sampler.normaliser());
  }
  std::vector<ScoringClip> clips;
  std::vector<EffortTable> own;
  StandardEval out;
  for (auto& c : picked) {
    EffortTable e = compute_effort(hml::recover_from_ric(c.features), grouping);
    try {
      request(c, e, clips.size(), 0, 0.0);
    } catch (const Error& err) {
      // A clip whose effort the run cannot be asked for (beyond its limits) is left out, and counted.
      ++out.skipped;
      log::warn("eval standard: ", c.id, " left out: ", err.what());
      continue;
    }
    clips.push_back(std::move(c));
    own.push_back(std::move(e));
  }
  if (clips.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, data->describe(), "fewer than 2 usable clips to score");
  const int mm_n = o.mm_samples >= 2 ? std::min<int>(o.mm_captions, static_cast<int>(clips.size())) : 0;
  const int mm_k = mm_n > 0 ? o.mm_samples : 0;
  // MultiModality's captions: clips evenly spaced over the split, each with its own caption.
  std::vector<int> mm_slot(clips.size(), -1);
  for (int c = 0; c < mm_n; ++c) mm_slot[static_cast<size_t>(c) * clips.size() / static_cast<size_t>(mm_n)] = c;
  log::info("eval standard: ", clips.size(), " clip(s) of ", data->describe(), ", ", o.repeats, " repeat(s), ", seeds,
            " seed(s), requests ", o.requests, ", ", sampler_text(sampler, o.steps), "; MultiModality ", mm_k,
            " motions x ", mm_n, " captions");

  QualityOptions qo;
  qo.seed = o.seed;
  qo.batch = r_precision_batch(clips);
  RealScoring real = score_real_clips(evaluator, clips, o.repeats, qo);
  out.run = sampler.dir();
  out.evaluator = evaluator.dir();
  out.split = data->describe();
  out.requests = o.requests;
  out.clips = static_cast<int>(clips.size());
  out.repeats = o.repeats;
  out.seeds = seeds;
  out.steps = o.steps;
  out.mm_captions = mm_n;
  out.mm_samples = mm_k;
  out.r_precision_batch = qo.batch;
  out.r_precision_batches = real.row.r_precision_batches;
  out.retrieval = real.retrieval;
  if (!o.floor_split.empty())
    out.floor = floor_from_split(evaluator, cfg, o.floor_split, o.floor_draws, real, qo, multiple, lim.min_frames,
                                 lim.max_frames);
  out.rows.push_back(real.row);
  const std::vector<Embeddings> texts(static_cast<size_t>(o.repeats), real.texts);
  {
    QualitySet recon;
    recon.name = "VAE reconstruction";
    std::vector<const NdArray*> features;
    std::vector<SampleResult> results;
    std::vector<MotionMeasures> measures;
    for (const auto& c : clips) results.push_back(sampler.reconstruct(c.features));
    for (const auto& r : results) {
      features.push_back(&r.features);
      measures.push_back(measure_motion(r.joints, sampler.skeleton()));
    }
    recon.motions.assign(static_cast<size_t>(o.repeats), evaluator.embed_motions(features));
    recon.texts = texts;
    recon.measures.assign(static_cast<size_t>(o.repeats), measures);
    out.rows.push_back(score_quality(recon, real.reference, qo));
  }
  std::vector<int> seed_of_repeat;
  for (int r = 0; r < o.repeats; ++r) seed_of_repeat.push_back(r % seeds);
  for (double w : terms) {
    struct Job {
      size_t clip;
      int seed;
    };
    std::vector<Job> jobs;
    std::vector<SampleRequest> requests;
    for (int s = 0; s < std::max(seeds, mm_k); ++s)
      for (size_t i = 0; i < clips.size(); ++i) {
        if (s >= seeds && mm_slot[i] < 0) continue;
        jobs.push_back({i, s});
        requests.push_back(request(clips[i], own[i], i, s, w));
      }
    const size_t n = clips.size();
    std::vector<std::vector<std::vector<float>>> emb(static_cast<size_t>(std::max(seeds, mm_k)), Embeddings(n));
    std::vector<std::vector<MotionMeasures>> pl(static_cast<size_t>(seeds), std::vector<MotionMeasures>(n));
    std::vector<NamedError> err(static_cast<size_t>(seeds) * n);
    sample_all(sampler, requests, o.batch, "eval standard (effort term " + fixed(w, 2) + ")",
               [&](size_t k, const SampleResult& r) {
                 const Job& j = jobs[k];
                 emb[static_cast<size_t>(j.seed)][j.clip] = evaluator.embed_motions({&r.features})[0];
                 if (j.seed < seeds) {
                   pl[static_cast<size_t>(j.seed)][j.clip] = measure_motion(r.joints, sampler.skeleton());
                   err[static_cast<size_t>(j.seed) * n + j.clip] = named_error(requests[k], r);
                 }
               });
    QualitySet set;
    set.name = "generated, effort term " + fixed(w, 2);
    set.effort_term = fixed(w, 2);
    // The mean named error over the motions of `used` seeds, `copies` times (nothing where the
    // requests name no metric).
    auto add_error = [&](const std::vector<size_t>& used, size_t copies) {
      double peak = 0, coll = 0;
      int np = 0, nc = 0;
      for (size_t s : used)
        for (size_t i = 0; i < n; ++i) {
          const NamedError& e = err[s * n + i];
          if (e.peaks) peak += e.peak / e.peaks, ++np;
          if (e.collectives) coll += e.collective / e.collectives, ++nc;
        }
      if (!np && !nc) return;
      for (size_t c = 0; c < copies; ++c)
        set.mae_peak.push_back(np ? peak / np : 0.0), set.mae_collective.push_back(nc ? coll / nc : 0.0);
    };
    if (o.samples_per_request > 1) {
      // Every seed's motion of every request in one set (keyed by its clip): a larger sample of
      // the model, one draw of it, so its repeats only re-batch it and there is no interval.
      Embeddings m, t;
      std::vector<MotionMeasures> ms;
      std::vector<size_t> used;
      for (size_t s = 0; s < static_cast<size_t>(seeds); ++s) {
        used.push_back(s);
        for (size_t i = 0; i < n; ++i) {
          m.push_back(emb[s][i]);
          t.push_back(texts[0][i]);
          ms.push_back(pl[s][i]);
          set.keys.push_back(real.reference.keys[i]);
        }
      }
      set.name += ", " + std::to_string(seeds) + " samples per request";
      set.motions.assign(static_cast<size_t>(o.repeats), m);
      set.texts.assign(static_cast<size_t>(o.repeats), t);
      set.measures.assign(static_cast<size_t>(o.repeats), ms);
      set.seed_of_repeat.assign(static_cast<size_t>(o.repeats), 0);
      add_error(used, static_cast<size_t>(o.repeats));
    } else {
      set.texts = texts;
      set.seed_of_repeat = seed_of_repeat;
      for (int r = 0; r < o.repeats; ++r) {
        const size_t s = static_cast<size_t>(seed_of_repeat[static_cast<size_t>(r)]);
        set.motions.push_back(emb[s]);
        set.measures.push_back(pl[s]);
        add_error({s}, 1);
      }
    }
    // Every motion of a group comes from the same caption (the clip's own), with another seed.
    for (size_t i = 0; i < n; ++i) {
      if (mm_slot[i] < 0) continue;
      Embeddings g;
      for (int s = 0; s < mm_k; ++s) g.push_back(emb[static_cast<size_t>(s)][i]);
      set.multimodal.push_back(std::move(g));
    }
    out.rows.push_back(score_quality(set, real.reference, qo));
  }
  return out;
}

StandardEval run_standard_runs(const std::vector<std::string>& runs, const std::vector<std::string>& overrides,
                               EvaluatorRun& evaluator, const StandardOptions& o) {
  if (runs.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, "--runs", "at least 2 runs (training seeds of one recipe) are needed");
  for (size_t k = 0; k < runs.size(); ++k)
    for (size_t m = 0; m < k; ++m)
      if (std::filesystem::weakly_canonical(runs[k]) == std::filesystem::weakly_canonical(runs[m]))
        throw Error(ErrorCode::kInvalidArgument, "--runs", runs[k] + " is named twice: each run is one training seed");
  StandardEval out;
  std::map<std::string, std::vector<QualityRow>> generated;
  std::vector<std::string> order;
  for (size_t k = 0; k < runs.size(); ++k) {
    RunSampler sampler(runs[k], overrides);
    StandardOptions ok = o;
    if (!o.steps_given) ok.steps = std::min(o.steps, sampler.limits().max_steps);
    if (k > 0) ok.floor_split.clear();  // the same data: one floor
    StandardEval e = run_standard(sampler, evaluator, ok);
    if (k == 0) {
      out = e;
      out.rows.clear();
      out.run = join(runs, ",");
      for (const auto& r : e.rows)
        if (r.effort_term.empty() && r.name != "VAE reconstruction") out.rows.push_back(r);  // the real rows
    } else if (e.clips != out.clips || e.split != out.split) {
      throw Error(ErrorCode::kInvalidArgument, runs[k],
                  std::to_string(e.clips) + " clips of " + e.split + " scored against the first run's " +
                      std::to_string(out.clips) + " of " + out.split + ": the runs do not share their data");
    }
    for (auto& r : e.rows) {
      if (r.effort_term.empty() && r.name != "VAE reconstruction") continue;
      if (!generated.count(r.name)) order.push_back(r.name);
      generated[r.name].push_back(r);
      r.name = runs[k] + ": " + r.name;
      out.rows.push_back(r);
    }
  }
  for (const auto& name : order) out.rows.push_back(aggregate_rows(name, generated[name]));
  return out;
}

StandardEval run_standard_motions(EvaluatorRun& evaluator, const std::string& motions_dir, const StandardOptions& o) {
  check_floor_split(o.split, o.floor_split);
  Config cfg = evaluator.config();
  cfg.set("data.augmented", YAML::Node(o.augmented), Source{"eval standard"});
  cfg.set("data.warped", YAML::Node(false), Source{"eval standard"});
  if (!o.data_root.empty()) cfg.set("data.root", YAML::Node(o.data_root), Source{"eval standard"});
  const int multiple = evaluator.frame_multiple();
  const int min_frames = static_cast<int>(cfg.at("data.min_frames").as<long>());
  const int max_frames = static_cast<int>(cfg.at("data.max_frames").as<long>());
  // The folder first: a bad one fails before anything is embedded.
  const auto folder = read_motion_folder(motions_dir, multiple, min_frames, max_frames);
  auto data = open_split(cfg, o.split, "eval standard");
  std::vector<ScoringClip> clips =
      scoring_clips(*data, read_index_labels(cfg.at("data.root").as<std::string>()), multiple, min_frames, max_frames);
  QualityOptions qo;
  qo.seed = o.seed;
  qo.batch = r_precision_batch(clips);
  RealScoring real = score_real_clips(evaluator, std::move(clips), o.repeats, qo);
  StandardEval out;
  out.run = motions_dir;
  out.evaluator = evaluator.dir();
  out.split = data->describe();
  out.requests = "the folder's captions";
  out.clips = static_cast<int>(real.clips.size());
  out.repeats = o.repeats;
  out.seeds = 1;
  out.r_precision_batch = qo.batch;
  out.r_precision_batches = real.row.r_precision_batches;
  out.retrieval = real.retrieval;
  if (!o.floor_split.empty())
    out.floor =
        floor_from_split(evaluator, cfg, o.floor_split, o.floor_draws, real, qo, multiple, min_frames, max_frames);
  out.rows.push_back(real.row);

  std::vector<ScoringClip> motions;
  for (const auto& m : folder) {
    ScoringClip c;
    c.id = m.name;
    c.features = m.features;
    c.caption = m.caption;
    c.captions = {m.caption};
    motions.push_back(std::move(c));
  }
  key_by_shared_captions(motions);
  const EmbeddedClips e = embed_clips(evaluator, motions);
  QualitySet set;
  set.name = std::filesystem::path(motions_dir).lexically_normal().filename().string();
  if (set.name.empty())
    set.name = std::filesystem::path(motions_dir).lexically_normal().parent_path().filename().string();
  for (const auto& c : motions) set.keys.push_back(c.key);
  set.motions.assign(static_cast<size_t>(o.repeats), e.motions);
  set.texts.assign(static_cast<size_t>(o.repeats), e.texts);
  set.measures.assign(static_cast<size_t>(o.repeats), e.measures);
  // One set of motions: its repeats only re-batch it, so no interval over them.
  set.seed_of_repeat.assign(static_cast<size_t>(o.repeats), 0);
  QualityOptions fo = qo;
  fo.batch = std::min(qo.batch, r_precision_batch(motions));
  if (fo.batch < qo.batch)
    log::warn("eval standard: R-precision of the folder in batches of ", fo.batch, " (its distinct captions), not ",
              qo.batch, ": chance top-1 is 1/", fo.batch);
  out.rows.push_back(score_quality(set, real.reference, fo));
  log::info("eval standard: ", folder.size(), " motion(s) of ", motions_dir, " against ", out.clips,
            " real clip(s) of ", out.split);
  return out;
}

namespace {

Schema standard_flags() {
  Schema s;
  text_flag(s, "run", "DIR: the trained run");
  text_flag(s, "runs", "DIR,DIR,...: several training seeds of one recipe");
  text_flag(s, "motions", "DIR: any system's motions (NAME.npy and captions.tsv) instead of a run");
  common_flag(s, "evaluator");
  common_flag(s, "out");
  common_flag(s, "batch");
  common_flag(s, "data");
  common_flag(s, "effort-guidance");
  common_flag(s, "effort-term");
  s.integer("floor-draws", 20, 2, 1000, "samples of the floor split, as many as the scored clips each");
  text_flag(s, "floor-split", "the split the floor is drawn from (none: no floor)");
  s.integer("limit", 0, 0, 1000000, "clips scored, evenly spaced over the split (0: all)");
  s.integer("mm-captions", 100, 0, 100000, "MultiModality's captions");
  s.integer("mm-samples", 10, 0, 1000, "MultiModality's motions per caption (0 or 1: none)");
  s.integer("repeats", 20, 1, 1000, "repeats (each scores one sampling seed's motions)");
  s.string("requests", "own-effort", "what each request asks: own-effort, one-region or caption");
  s.integer("samples-per-request", 1, 1, 100, "sampling seeds pooled into one set per request");
  integer_flag(s, "seeds", 1, 1000, "sampling seeds (default: --repeats)");
  common_flag(s, "split");
  common_flag(s, "steps");
  common_flag(s, "threads");
  s.boolean("augmented", false, "score the speed-augmented split");
  common_flag(s, "json");
  return s;
}

int run_standard_command(const Args& args) {
  args.require("out");
  const int sources = args.has("run") + args.has("runs") + args.has("motions");
  if (sources != 1)
    throw Error(ErrorCode::kInvalidArgument, "eval standard",
                "name exactly one of --run DIR, --runs DIR,DIR,... (training seeds of one recipe) or --motions DIR");
  EvaluatorRun evaluator(args.require("evaluator"));
  if (!EvaluatorRun::finished(evaluator.dir()))
    log::warn(evaluator.dir(),
              ": the evaluator has not finished training (no evaluator.json); scoring with its newest weights");
  StandardOptions o;
  o.split = split_flag(args, "split", "test");
  // The floor is drawn from another split: val for test (and comp), test for val; none for all.
  const std::string floor_default = o.split == "val" ? "test" : o.split == "all" ? "none" : "val";
  if (args.get("floor-split", floor_default) == "none")
    o.floor_split.clear();
  else
    o.floor_split = split_flag(args, "floor-split", floor_default);
  o.floor_draws = args.integer("floor-draws");
  o.augmented = args.has("augmented");
  o.data_root = args.text("data");
  o.limit = args.integer("limit");
  o.repeats = args.integer("repeats");
  o.samples_per_request = args.integer("samples-per-request");
  o.seeds = args.has("seeds") || o.samples_per_request == 1 ? args.integer("seeds", o.repeats, 1, 1000) : 0;
  o.batch = args.integer("batch");
  o.requests = args.text("requests");
  o.mm_captions = args.integer("mm-captions");
  o.mm_samples = args.integer("mm-samples");
  // Checked against the run's limits by the request validator, like every other request field.
  if (args.has("effort-guidance")) o.effort_guidance = parse_double(args.get("effort-guidance"), "--effort-guidance");
  if (args.has("effort-term"))
    for (const auto& w : split(args.get("effort-term"), ','))
      o.effort_terms.push_back(parse_double(trim(w), "--effort-term"));
  StandardEval e;
  if (args.has("motions")) {
    // A folder's motions are given, not sampled: the sampling options have nothing to act on.
    for (const char* f : {"limit", "seeds", "samples-per-request", "requests", "effort-term", "effort-guidance",
                          "steps", "batch", "mm-captions", "mm-samples"})
      if (args.has(f))
        throw Error(ErrorCode::kInvalidArgument, std::string("--") + f,
                    "does not apply to --motions (the folder's motions are scored as they are)");
    if (!args.positional().empty())
      throw Error(ErrorCode::kInvalidArgument, "eval standard",
                  "unexpected argument '" + args.positional()[0] + "' with --motions (no run to override)");
    e = run_standard_motions(evaluator, args.get("motions"), o);
  } else if (args.has("runs")) {
    std::vector<std::string> runs;
    for (const auto& r : split(args.get("runs"), ','))
      if (!trim(r).empty()) runs.push_back(trim(r));
    o.steps = args.integer("steps");
    o.steps_given = args.has("steps");
    e = run_standard_runs(runs, args.positional(), evaluator, o);
  } else {
    RunSampler sampler(args.require("run"), args.positional());
    o.steps = protocol_steps(args, sampler);
    e = run_standard(sampler, evaluator, o);
  }
  write_protocol_result(args, "standard", e.to_json());
  if (!args.has("json")) std::printf("%s", e.to_text().c_str());
  return 0;
}

}  // namespace

EFFORT_PROTOCOL_COMMAND(
    "standard",
    "text-to-motion quality (paper Table S3): FID, FID_k, FID_g, R-precision, MM-Dist, MultiModality and "
    "plausibility beside the effort error and an independent real floor",
    "  Generates a motion for every real clip of the split (its caption and length; its own measured effort with\n  "
    "own-effort, one region at x0.7 or x1.3 with one-region) for each of --seeds sampling seeds (default: --repeats)\n "
    " and scores them with the evaluator (`effort train-evaluator`) beside the real clips and the run's VAE\n  "
    "reconstructions of them. Repeat r scores seed r mod --seeds with its own R-precision batches (32 clips of\n  "
    "distinct captions) and Diversity pairs (300); intervals are Student-t 95 % over the sampling seeds.\n  "
    "--samples-per-request N pools N seeds' motions of every request into one set, scored whole each repeat.\n  One "
    "generated row per --effort-term value (default 0,1 where the requests name regions). FID_k and FID_g\n  (kinetic "
    "and geometric descriptors of the joints), foot skating, PFC, floor penetration and floating, jerk\n  and "
    "bone-length deviation, and the effort MAE of the named metrics stand beside each row.\n  The floor: --floor-draws "
    "samples of the --floor-split originals, as many as the scored clips, against them.\n  --runs: several training "
    "seeds of one recipe, each run's rows and an aggregate row per generated row\n  (training_seeds, a Student-t "
    "interval over the runs). --motions DIR: any system's motions instead of a run,\n  NAME.npy (joints T x 22 x 3, "
    "metres, Y up, 20 fps; or T x 263 HumanML3D features) and captions.tsv\n  (NAME<TAB>caption per line), the real "
    "clips from the evaluator's data (or --data). Writes OUT/standard.json.",
    standard_flags(), run_standard_command);

}  // namespace effort
