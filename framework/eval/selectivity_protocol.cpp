#include "framework/eval/selectivity_protocol.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"
#include "framework/data/clip_source.h"
#include "framework/data/prepare.h"
#include "framework/eval/consistency.h"
#include "framework/eval/protocol_command.h"
#include "framework/eval/selectivity_reference.h"

#include "framework/eval/sampling_protocol.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/region_tree.h"

namespace effort {

Selectivity run_selectivity(RunSampler& sampler, const std::vector<EvalPrompt>& prompts, const ProtocolOptions& o) {
  const std::vector<std::string>& regions = sampler.normaliser().regions;
  struct Job {
    size_t target;  // index into `groups`
    double scale;
    int seed;
  };
  std::vector<Job> jobs;
  std::vector<SampleRequest> requests;
  std::vector<std::pair<size_t, size_t>> groups;  // (prompt, region)
  for (size_t p = 0; p < prompts.size(); ++p)
    for (size_t g = 0; g < regions.size(); ++g) {
      groups.push_back({p, g});
      for (double scale : o.scales)
        for (int seed = 0; seed < o.seeds; ++seed) {
          EffortRequest q = protocol_request(prompts[p].text, o, seed);
          RegionTarget t;
          t.scale = scale;
          q.regions.push_back({regions[g], t});
          jobs.push_back({groups.size() - 1, scale, seed});
          requests.push_back(resolve_request(q, sampler.limits(), sampler.normaliser()));
        }
    }
  std::vector<std::vector<EvalSample>> samples(groups.size());
  std::vector<Plausibility> plausibility;
  sample_all(sampler, requests, o.batch, "selectivity", [&](size_t i, const SampleResult& r) {
    samples[jobs[i].target].push_back({jobs[i].scale, jobs[i].seed, r.measured, {}});
    plausibility.push_back(measure_plausibility(r.joints, sampler.skeleton()));
  });
  const SkeletonDef& sk = sampler.skeleton();
  const Grouping& grouping = sampler.regions();
  // Regions named otherwise than the skeleton's grouping: nothing is known to ride on anything.
  const auto carried =
      regions == grouping.group_names ? carried_regions(sk, grouping) : std::vector<std::vector<bool>>{};
  std::vector<SelectivityTarget> targets;
  for (size_t k = 0; k < groups.size(); ++k)
    targets.push_back(
        selectivity_target(prompts[groups[k].first], groups[k].second, samples[k],
                           groups[k].second < carried.size() ? carried[groups[k].second] : std::vector<bool>{}));
  Selectivity s = summarise_selectivity(std::move(targets));
  s.plausibility = mean_plausibility(plausibility);
  s.has_plausibility = true;
  return s;
}

namespace {

/// The summary lines of a selectivity result (a model's or real motion's); `unit`: what a target pairs with a region.
void print_selectivity(const Selectivity& s, const char* unit) {
  std::printf("one region scaled 0.7 .. 1.3, the others at 1 (%zu %s x region targets):\n", s.targets.size(), unit);
  std::printf(
      "  target rho: peak %.3f, collective %.3f; controlled (p < 0.05, rho > 0.5): peak %.1f %%, collective %.1f %%\n",
      s.target_peak_rho, s.target_collective_rho, s.controlled_peak_pct, s.controlled_collective_pct);
  std::printf(
      "  leakage (mean |rho| of the other regions): peak %.3f, collective %.3f (regions that ignore the scale score "
      "%.3f)\n",
      s.leak_peak, s.leak_collective, s.leak_noise_floor);
  std::printf("  leakage into regions not riding on the target: peak %.3f, collective %.3f\n", s.uncarried_peak,
              s.uncarried_collective);
  std::printf(
      "  change of the other regions, mean |gain - 1|: peak %.3f, collective %.3f (not riding on the target: %.3f, "
      "%.3f)\n",
      s.others_change_peak, s.others_change_collective, s.uncarried_change_peak, s.uncarried_change_collective);
  std::printf("  gain of the target, largest over smallest scale: peak x%.2f, collective x%.2f (asked x%.2f)\n",
              s.gain_peak, s.gain_collective, s.requested_gain);
  const ElasticitySummary& e = s.elasticity;
  std::printf(
      "elasticity (slope of log effort on log scale, seed fixed effects; 95 %% bootstrap over prompts and seeds, %d "
      "resamples):\n",
      e.bootstrap);
  std::printf(
      "  target: peak %.3f [%.3f, %.3f], collective %.3f [%.3f, %.3f] (asked 1); slope != 0 (permutation p < 0.05): "
      "%.1f %% / %.1f %%\n",
      e.target_peak.value, e.target_peak.lo, e.target_peak.hi, e.target_collective.value, e.target_collective.lo,
      e.target_collective.hi, e.target_significant_peak_pct, e.target_significant_collective_pct);
  std::printf(
      "  leakage (others' mean |slope| / target's): peak %.3f [%.3f, %.3f], collective %.3f [%.3f, %.3f]; others' "
      "slopes != 0: %.1f %% / %.1f %%\n",
      e.leak_peak.value, e.leak_peak.lo, e.leak_peak.hi, e.leak_collective.value, e.leak_collective.lo,
      e.leak_collective.hi, e.others_significant_peak_pct, e.others_significant_collective_pct);
  if (s.has_plausibility)
    std::printf(
        "  plausibility of the motions: foot skating %.4f m/frame, penetration %.4f m, floating %.4f m, jerk %.1f "
        "m/s^3, bone deviation %.4f m\n",
        s.plausibility.foot_skate, s.plausibility.penetration, s.plausibility.floating, s.plausibility.jerk,
        s.plausibility.bone_deviation);
  std::printf("  %-14s %12s %12s %12s %14s\n", "target", "rho peak", "leak peak", "gain peak", "others |g-1|");
  const size_t n = s.targets.empty() ? 0 : s.targets[0].by_region.regions.size();
  for (size_t g = 0; g < n; ++g) {
    double rho = 0, leak = 0, gain = 0, change = 0;
    int k = 0;
    for (const auto& t : s.targets)
      if (t.target_index == g)
        rho += t.by_region.peak[g].rho, leak += t.leak_peak, gain += t.gain_peak, change += t.others_change_peak, ++k;
    if (k)
      std::printf("  %-14s %12.3f %12.3f %12.2f %14.3f\n", s.targets[0].by_region.regions[g].c_str(), rho / k, leak / k,
                  gain / k, change / k);
  }
}

Schema selectivity_flags() {
  Schema s = sampling_protocol_flags(1);
  s.string("prompts", "experiments/eval/prompts.yaml", "the prompt file");
  text_flag(s, "reference", "OUT/selectivity-reference.json: real mocap under local control, printed beside");
  return s;
}

int run_selectivity_command(const Args& args) {
  args.require("out");
  auto prompts = load_eval_prompts(args.text("prompts"));
  RunSampler sampler(args.require("run"), args.positional());
  ProtocolOptions o = protocol_options(args, sampler);
  log::info("selectivity: ", prompts.size(), " prompts x ", sampler.normaliser().regions.size(), " target regions x ",
            o.scales.size(), " scales x ", o.seeds, " seeds, ", o.frames, " frames, ", sampler_text(sampler, o.steps),
            o.effort_guidance ? ", effort guidance " + fixed(*o.effort_guidance, 2) : "");
  // Real mocap under purely local control (`eval selectivity-reference`), read whole before
  // sampling so that a bad file fails at once.
  std::optional<std::map<std::string, double>> reference;
  if (args.has("reference")) {
    const std::string path = args.get("reference");
    const Json doc = read_json_file(path);
    reference.emplace();
    for (const char* key : {"leakage_peak", "leakage_collective", "target_peak", "target_collective"})
      for (const char* part : {"value", "lo", "hi"}) {
        const Json::json_pointer at("/summary/elasticity/" + std::string(key) + "/" + part);
        if (!doc.contains(at) || !doc.at(at).is_number())
          throw Error(ErrorCode::kInvalidArgument, path,
                      "not a selectivity-reference.json with an elasticity summary: no number at " + at.to_string());
        (*reference)[std::string(key) + "." + part] = doc.at(at).get<double>();
      }
  }
  Selectivity s = run_selectivity(sampler, prompts, o);
  write_protocol_result(args, "selectivity", s.to_json());
  if (args.has("json")) return 0;
  print_selectivity(s, "prompt");
  if (reference) {
    auto& r = *reference;
    std::printf(
        "  real mocap under local control (%s): leakage peak %.3f [%.3f, %.3f], collective %.3f [%.3f, %.3f]; target "
        "%.3f / %.3f\n",
        args.get("reference").c_str(), r["leakage_peak.value"], r["leakage_peak.lo"], r["leakage_peak.hi"],
        r["leakage_collective.value"], r["leakage_collective.lo"], r["leakage_collective.hi"], r["target_peak.value"],
        r["target_collective.value"]);
  }
  return 0;
}

Schema selectivity_reference_flags() {
  Schema s;
  common_flag(s, "out");
  s.string("contents", "walk,wave-both-hands,punch", "the contents taken, comma-separated");
  s.integer("frames", 120, 1, 10000,
            "the first frames of each clip measured (fewer where it is shorter at the largest scale)");
  s.integer("per-content", 3, 1, 1000, "clips per content");
  text_flag(s, "preset", "the BVH import preset");
  text_flag(s, "source", "the Bandai-Namco folder (default: ../shared/data/bandai-namco)");
  common_flag(s, "json");
  return s;
}

int run_selectivity_reference_command(const Args& args) {
  args.require("out");
  const std::string source = args.get("source", shared_data_dir() + "/data/bandai-namco");
  const auto contents = split(args.text("contents"), ',');
  const int per_content = args.integer("per-content");
  SelectivityReferenceOptions o;
  o.frames = args.integer("frames", o.min_frames, 10000);
  o.preset = args.get("preset", o.preset);
  std::map<std::string, int> taken;
  std::vector<ClipFile> clips;
  for_each_clip(source, [&](ClipFile&& f) {
    const std::string content = labels_from_name(f.name).content;
    if (std::find(contents.begin(), contents.end(), content) == contents.end() || taken[content] >= per_content) return;
    ++taken[content];
    clips.push_back(std::move(f));
  });
  for (const auto& c : contents)
    if (!taken[c]) throw Error(ErrorCode::kNotFound, source, "no clip with content '" + c + "' (--contents)");
  log::info("selectivity reference: ", clips.size(), " real clips x 7 target regions x ", o.scales.size(),
            " paces, first ", o.frames, " frames (fewer where a clip is shorter at x", fixed(o.scales.back(), 1), ")");
  int skipped = 0;
  Selectivity s = real_motion_selectivity(clips, o, &skipped);
  if (skipped) log::warn(skipped, " clip(s) shorter than ", o.min_frames, " frames at the largest pace were left out");
  if (s.targets.empty())
    throw Error(ErrorCode::kInvalidArgument, source,
                "every chosen clip is shorter than " + std::to_string(o.min_frames) + " frames at the largest pace");
  write_protocol_result(args, "selectivity-reference", s.to_json());
  if (!args.has("json")) print_selectivity(s, "clip");
  return 0;
}

}  // namespace

EFFORT_PROTOCOL_COMMAND(
    "selectivity",
    "one region's effort scaled, the others at 1: its Spearman rho and the leakage into the other regions",
    "  Reports the elasticity (the slope of log effort on log scale with seed fixed effects; leakage = the other\n"
    "  regions' mean |slope| over the target's, with bootstrap intervals and permutation tests) beside the rank\n"
    "  statistics, the plausibility of the motions, and with --reference the same for real mocap under local control.\n"
    "  Writes OUT/selectivity.json.\n"
    "  --seeds N --steps N --frames N give a reduced version of the same protocol (defaults: the paper's).",
    selectivity_flags(), run_selectivity_command);
EFFORT_PROTOCOL_COMMAND(
    "selectivity-reference",
    "selectivity of real mocap under purely local control: each clip's target region replays its own motion at the "
    "scales",
    "  Each clip is measured over its first --frames frames, or fewer where it is shorter at the largest scale.\n"
    "  The leakage that world-space effort implies when nothing but the target's own joints change (regions riding on "
    "it\n"
    "  follow): the floor for `eval selectivity`. Writes OUT/selectivity-reference.json.",
    selectivity_reference_flags(), run_selectivity_reference_command);

}  // namespace effort
