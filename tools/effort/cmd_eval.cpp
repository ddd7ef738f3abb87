// effort eval consistency | selectivity | effort-mae | modulation --run DIR --out OUT [...]
// effort eval report --sweep DIR [--json]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"
#include "framework/data/clip_source.h"
#include "framework/data/prepare.h"
#include "framework/eval/calibrate_protocol.h"
#include "framework/eval/consistency_protocol.h"
#include "framework/eval/edit_protocol.h"
#include "framework/eval/effort_mae_protocol.h"
#include "framework/eval/modulation_protocol.h"
#include "framework/eval/recipe_chart.h"
#include "framework/eval/recipe_comparison.h"
#include "framework/eval/report.h"
#include "framework/eval/selectivity_protocol.h"
#include "framework/eval/selectivity_reference.h"
#include "framework/eval/standard_protocol.h"
#include "framework/eval/trend_plot.h"
#include "framework/motion/npy.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace fs = std::filesystem;
namespace {

const std::set<std::string> kProtocolFlags = {"run",   "out",     "seeds",  "steps",           "prompts",
                                              "batch", "threads", "frames", "effort-guidance", "effort-term"};

/// The flags every sampling protocol shares, checked against the run's limits.
ProtocolOptions protocol_options(const Args& args, RunSampler& sampler, int default_seeds) {
  ProtocolOptions o;
  o.seeds = args.integer("seeds", default_seeds, 1, 100);
  o.steps = args.integer("steps", 50, 1, sampler.limits().max_steps);
  o.frames = args.integer("frames", 120, sampler.limits().min_frames, sampler.limits().max_frames);
  o.batch = args.integer("batch", 8, 1, 256);
  // Checked against the run's limit by the request validator, like every other request field.
  if (args.has("effort-guidance")) o.effort_guidance = parse_double(args.get("effort-guidance"), "--effort-guidance");
  if (args.has("effort-term")) o.effort_term = parse_double(args.get("effort-term"), "--effort-term");
  return o;
}

/// The split a protocol reads: --split dev (the val split: where settings are chosen), test (where
/// results are reported), comp (the compositional test: pairs of content and style no other split
/// holds), train, val or all; `flag` names the option in errors.
std::string split_flag(const Args& args, const std::string& flag, const std::string& fallback) {
  std::string s = args.get(flag, fallback);
  if (s == "dev") s = "val";
  if (s != "train" && s != "val" && s != "test" && s != "comp" && s != "all")
    throw Error(ErrorCode::kInvalidArgument, "--" + flag,
                "'" + args.get(flag, fallback) + "' is not one of: dev (= val), test, comp, train, val, all");
  return s;
}

/// Writes OUT/NAME.json (creating OUT) and prints it with --json.
void write_result(const Args& args, const std::string& name, const Json& result) {
  const std::string out = args.require("out");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error(ErrorCode::kIo, out, "cannot create the output folder: " + ec.message());
  const std::string json = dump_json(result);
  write_file_atomic(out + "/" + name + ".json", json + "\n");
  if (args.has("json")) std::printf("%s\n", json.c_str());
  log::info("wrote ", out, "/", name, ".json");
}

int run_consistency_cmd(const std::vector<std::string>& argv) {
  Args args(argv, kProtocolFlags, {"json", "no-plots"}, "eval consistency");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  args.require("out");
  auto prompts = load_eval_prompts(args.get("prompts", "experiments/eval/prompts.yaml"));
  RunSampler sampler(args.require("run"), args.positional());
  ProtocolOptions o = protocol_options(args, sampler, 3);
  log::info("consistency: ", prompts.size(), " prompts x ", o.scales.size(), " scales x ", o.seeds, " seeds, ",
            o.frames, " frames, DDIM ", o.steps, ", guidance ", sampler.limits().default_guidance);
  Consistency c = run_consistency(sampler, prompts, o);
  write_result(args, "consistency", c.to_json());
  if (!args.has("no-plots")) {
    auto files = write_trend_plots(c, args.require("out") + "/trends");
    log::info("wrote ", files.size(), " trend plot(s) to ", args.require("out"), "/trends/");
  }
  if (args.has("json")) return 0;
  std::printf("structural monotonicity (p < 0.05, rho > 0.5), %zu prompts x 7 regions:\n", c.prompts.size());
  std::printf("  seed-averaged points: peak %.1f %%, collective %.1f %%\n", c.peak_pct, c.collective_pct);
  std::printf("  all %d samples:       peak %.1f %%, collective %.1f %%\n", static_cast<int>(o.scales.size()) * o.seeds,
              c.peak_pct_all, c.collective_pct_all);
  std::printf("Laban monotonicity per prompt: weight %.1f %%, time %.1f %%, flow %.1f %%\n", c.weight_pct, c.time_pct,
              c.flow_pct);
  std::printf("%-30s %s\n", "prompt", "peak rho per region (root .. head)");
  for (const auto& p : c.prompts) {
    std::printf("%-30s", p.prompt.text.c_str());
    for (const auto& s : p.peak) std::printf(" %6.2f%s", s.rho, controlled(s) ? "*" : " ");
    std::printf("\n");
  }
  return 0;
}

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

int run_selectivity_cmd(const std::vector<std::string>& argv) {
  std::set<std::string> flags = kProtocolFlags;
  flags.insert("reference");
  Args args(argv, flags, {"json"}, "eval selectivity");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  args.require("out");
  auto prompts = load_eval_prompts(args.get("prompts", "experiments/eval/prompts.yaml"));
  RunSampler sampler(args.require("run"), args.positional());
  ProtocolOptions o = protocol_options(args, sampler, 1);
  log::info("selectivity: ", prompts.size(), " prompts x ", sampler.normaliser().regions.size(), " target regions x ",
            o.scales.size(), " scales x ", o.seeds, " seeds, ", o.frames, " frames, DDIM ", o.steps,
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
  write_result(args, "selectivity", s.to_json());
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

int run_selectivity_reference_cmd(const std::vector<std::string>& argv) {
  Args args(argv, {"source", "contents", "per-content", "frames", "preset", "out"}, {"json"},
            "eval selectivity-reference");
  args.require("out");
  const std::string source = args.get("source", shared_data_dir() + "/data/bandai-namco");
  const auto contents = split(args.get("contents", "walk,wave-both-hands,punch"), ',');
  const int per_content = args.integer("per-content", 3, 1, 1000);
  SelectivityReferenceOptions o;
  o.frames = args.integer("frames", 120, o.min_frames, 10000);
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
  write_result(args, "selectivity-reference", s.to_json());
  if (!args.has("json")) print_selectivity(s, "clip");
  return 0;
}

int run_effort_mae_cmd(const std::vector<std::string>& argv) {
  Args args(
      argv,
      {"run", "out", "split", "data", "limit", "seeds", "steps", "batch", "threads", "effort-guidance", "effort-term"},
      {"json", "no-augmented"}, "eval effort-mae");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  args.require("out");
  RunSampler sampler(args.require("run"), args.positional());
  EffortMaeOptions o;
  o.split = split_flag(args, "split", "test");
  o.augmented = !args.has("no-augmented");
  o.data_root = args.get("data", "");
  o.limit = args.integer("limit", 0, 0, 1000000);
  ProtocolOptions shared = protocol_options(args, sampler, 1);
  o.seeds = shared.seeds;
  o.steps = shared.steps;
  o.batch = shared.batch;
  o.effort_guidance = shared.effort_guidance;
  o.effort_term = shared.effort_term;
  EffortMae m = run_effort_mae(sampler, o);
  write_result(args, "effort-mae", m.to_json());
  if (args.has("json")) return 0;
  std::printf("effort MAE over %d clip(s) of %s (peak m/frame at 20 fps, collective m):\n", m.clips, m.split.c_str());
  std::printf("  %-22s %10s %10s\n", "", "peak", "collective");
  std::printf("  %-22s %10.4f %10.3f\n", "its own effort", m.requested.peak_mean, m.requested.collective_mean);
  std::printf("  %-22s %10.4f %10.3f\n", "typical effort (ref.)", m.typical.peak_mean, m.typical.collective_mean);
  for (size_t g = 0; g < m.regions.size(); ++g)
    std::printf("  %-22s %10.4f %10.3f   (typical %.4f %.3f)\n", m.regions[g].c_str(), m.requested.peak[g],
                m.requested.collective[g], m.typical.peak[g], m.typical.collective[g]);
  std::printf("  %-22s %12s %12s %12s %12s %12s\n", "plausibility", "skate m/fr.", "penetr. m", "floating m",
              "jerk m/s^3", "bone dev. m");
  const std::pair<const char*, const Plausibility*> rows[] = {{"the clips", &m.clips_plausibility},
                                                              {"its own effort", &m.requested_plausibility},
                                                              {"typical effort", &m.typical_plausibility}};
  for (const auto& [name, p] : rows)
    std::printf("  %-22s %12.4f %12.4f %12.4f %12.1f %12.4f\n", name, p->foot_skate, p->penetration, p->floating,
                p->jerk, p->bone_deviation);
  return 0;
}

int run_modulation_cmd(const std::vector<std::string>& argv) {
  Args args(argv, {"run", "out", "seeds", "steps", "frames", "batch", "threads", "effort-guidance", "effort-term"},
            {"json"}, "eval modulation");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  args.require("out");
  RunSampler sampler(args.require("run"), args.positional());
  ProtocolOptions o = protocol_options(args, sampler, 3);
  Modulation m = run_modulation(sampler, o);
  write_result(args, "modulation", m.to_json());
  if (!args.has("json")) std::printf("%s", m.to_text().c_str());
  return 0;
}

int run_standard_cmd(const std::vector<std::string>& argv) {
  Args args(argv,
            {"run",
             "runs",
             "motions",
             "evaluator",
             "out",
             "split",
             "data",
             "limit",
             "repeats",
             "seeds",
             "steps",
             "batch",
             "threads",
             "requests",
             "effort-term",
             "effort-guidance",
             "mm-captions",
             "mm-samples",
             "floor-split",
             "floor-draws",
             "samples-per-request"},
            {"json", "augmented"}, "eval standard");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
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
  o.floor_draws = args.integer("floor-draws", 20, 2, 1000);
  o.augmented = args.has("augmented");
  o.data_root = args.get("data", "");
  o.limit = args.integer("limit", 0, 0, 1000000);
  o.repeats = args.integer("repeats", 20, 1, 1000);
  o.samples_per_request = args.integer("samples-per-request", 1, 1, 100);
  o.seeds = args.has("seeds") || o.samples_per_request == 1 ? args.integer("seeds", o.repeats, 1, 1000) : 0;
  o.batch = args.integer("batch", 8, 1, 256);
  o.requests = args.get("requests", "own-effort");
  o.mm_captions = args.integer("mm-captions", 100, 0, 100000);
  o.mm_samples = args.integer("mm-samples", 10, 0, 1000);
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
    o.steps = args.integer("steps", 50, 1, 1000);
    e = run_standard_runs(runs, args.positional(), evaluator, o);
  } else {
    RunSampler sampler(args.require("run"), args.positional());
    o.steps = args.integer("steps", 50, 1, sampler.limits().max_steps);
    e = run_standard(sampler, evaluator, o);
  }
  write_result(args, "standard", e.to_json());
  if (!args.has("json")) std::printf("%s", e.to_text().c_str());
  return 0;
}

int run_calibrate_cmd(const std::vector<std::string>& argv) {
  Args args(argv, {"evaluator", "out", "split", "floor-split", "floor-draws", "data", "limit", "repeats", "threads"},
            {"json"}, "eval calibrate");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  args.require("out");
  if (!args.positional().empty())
    throw Error(ErrorCode::kInvalidArgument, "eval calibrate",
                "unexpected argument '" + args.positional()[0] + "' (calibration scores real clips: no run settings)");
  EvaluatorRun evaluator(args.require("evaluator"));
  CalibrateOptions o;
  o.split = split_flag(args, "split", "test");
  o.floor_split = split_flag(args, "floor-split", o.split == "val" ? "test" : "val");
  o.floor_draws = args.integer("floor-draws", 20, 2, 1000);
  o.data_root = args.get("data", "");
  o.limit = args.integer("limit", 0, 0, 1000000);
  o.repeats = args.integer("repeats", 3, 1, 1000);
  Calibration c = run_calibration(evaluator, o);
  write_result(args, "calibration", c.to_json());
  if (!args.has("json")) std::printf("%s", c.to_text().c_str());
  return 0;
}

int run_edit_cmd(const std::vector<std::string>& argv) {
  Args args(argv,
            {"run", "out", "split", "data", "limit", "seeds", "steps", "threads", "effort-term", "regions", "scale",
             "strength"},
            {"json", "free-unnamed"}, "eval edit");
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  args.require("out");
  RunSampler sampler(args.require("run"), args.positional());
  EditEvalOptions o;
  o.split = split_flag(args, "split", "test");
  o.data_root = args.get("data", "");
  o.limit = args.integer("limit", 20, 0, 1000000);
  o.seeds = args.integer("seeds", 1, 1, 1000);
  o.steps = args.integer("steps", sampler.limits().default_steps, 1, sampler.limits().max_steps);
  if (args.has("effort-term")) o.effort_term = parse_double(args.get("effort-term"), "--effort-term");
  if (args.has("regions")) o.regions = split(args.get("regions"), ',');
  o.scale = parse_double(args.get("scale", "1.5"), "--scale");
  o.edit.strength = parse_double(args.get("strength", "0.5"), "--strength");
  check_edit_options(o.edit, "--strength");
  o.edit.keep_unnamed = !args.has("free-unnamed");
  EditEval e = run_edit_eval(sampler, o);
  write_result(args, "edit", e.to_json());
  if (args.has("json")) return 0;
  std::printf(
      "edits of %d clip(s) of %s, one region at a time at x%.2f its own effort, strength %.2f, %s; goals: peak within "
      "15 %%, collective within 25 %%, untouched joints within 2 cm beyond the VAE's error, skating at most +10 %%\n",
      e.clips, e.split.c_str(), o.scale, o.edit.strength,
      o.edit.keep_unnamed ? "the other regions' latent groups kept" : "the other regions free");
  std::printf("  %-12s %5s %9s %7s %9s %7s %11s %11s %9s %13s %11s %10s %10s\n", "region", "edits", "peak err", "<=15%",
              "coll err", "<=25%", "untouched m", "VAE alone m", "excess m", "excess local", "skate / VAE", "float +mm",
              "jerk / VAE");
  std::vector<EditScores> rows = e.per_region;
  rows.push_back(e.all);
  for (const EditScores& r : rows)
    std::printf("  %-12s %5d %9.3f %6.0f%% %9.3f %6.0f%% %11.4f %11.4f %9.4f %13.4f %11.2f %10.2f %10.2f\n",
                r.region.c_str(), r.edits, r.peak_error, 100 * r.peak_within, r.collective_error,
                100 * r.collective_within, r.untouched_m, r.reconstruction_m, r.excess_m, r.excess_local_m,
                r.skate / std::max(r.reconstruction_skate, 1e-12), 1000 * (r.floating - r.reconstruction_floating),
                r.jerk / std::max(r.reconstruction_jerk, 1e-12));
  std::printf("  the VAE's reconstruction of the inputs, the edited regions against the input's own effort:\n");
  for (const EditScores& r : rows)
    std::printf("  %-12s %5s %9.3f %6.0f%% %9.3f %6.0f%%\n", r.region.c_str(), "", r.reconstruction_peak_error,
                100 * r.reconstruction_peak_within, r.reconstruction_collective_error,
                100 * r.reconstruction_collective_within);
  if (e.transfer.transfers > 0)
    std::printf(
        "transfers of each clip's effort onto the next clip's caption (%d, every region): peak error %.3f (%.0f %% "
        "within 15 %%), collective error %.3f (%.0f %% within 25 %%)\n",
        e.transfer.transfers, e.transfer.peak_error, 100 * e.transfer.peak_within, e.transfer.collective_error,
        100 * e.transfer.collective_within);
  return 0;
}

int run_report_cmd(const std::vector<std::string>& argv) {
  Args args(argv, {"sweep", "compare", "chart", "labels", "row"}, {"json"}, "eval report");
  if (args.has("compare") == args.has("sweep"))
    throw Error(ErrorCode::kInvalidArgument, "eval report", "name one of --sweep DIR or --compare A.json,B.json");
  if (args.has("compare")) {
    const auto files = split(args.get("compare"), ',');
    if (files.size() < 2 || (files.size() > 2 && args.has("json")))
      throw Error(ErrorCode::kInvalidArgument, "--compare",
                  "expected standard.json files of `eval standard --runs`, A,B (A,B,C,... for Markdown and "
                  "--chart); got '" +
                      args.get("compare") + "'");
    std::vector<Json> docs;
    for (const auto& f : files) docs.push_back(read_json_file(f));
    if (args.has("chart")) {
      std::vector<std::string> labels =
          args.has("labels") ? split(args.get("labels"), ',') : std::vector<std::string>{};
      if (!labels.empty() && labels.size() != files.size())
        throw Error(ErrorCode::kInvalidArgument, "--labels",
                    "one label per --compare file: " + std::to_string(files.size()) + " files, " +
                        std::to_string(labels.size()) + " labels");
      std::vector<ChartRecipe> recipes;
      for (size_t i = 0; i < files.size(); ++i)
        recipes.push_back(
            {labels.empty() ? fs::path(files[i]).parent_path().filename().string() : labels[i], &docs[i]});
      write_png(args.get("chart"),
                recipe_chart(recipes, args.get("row", "generated, effort term 0.00"),
                             {"fid", "fid_k", "fid_g", "top1", "mm_dist", "foot_skate", "jerk", "pfc"}));
      log::info("wrote ", args.get("chart"));
    }
    if (!args.has("json")) {
      // The first recipe against each of the others.
      for (size_t i = 1; i < files.size(); ++i)
        std::printf(
            "%s%s", i > 1 ? "\n" : "",
            comparison_markdown(compare_recipes(docs[0], files[0], docs[i], files[i]), files[0], files[i]).c_str());
      return 0;
    }
    const auto rows = compare_recipes(docs[0], files[0], docs[1], files[1]);
    Json out = Json::array();
    for (const auto& r : rows)
      out.push_back({{"row", r.row},
                     {"metric", r.metric},
                     {"mean_a", json_number(r.test.mean_a)},
                     {"mean_b", json_number(r.test.mean_b)},
                     {"n_a", r.test.n_a},
                     {"n_b", r.test.n_b},
                     {"t", json_number(r.test.t)},
                     {"df", json_number(r.test.df)},
                     {"p", json_number(r.test.p)},
                     {"floor_sd", json_number(r.floor_sd)},
                     {"better", r.better},
                     {"verdict", r.verdict}});
    std::printf("%s\n", dump_json(out).c_str());
    return 0;
  }
  const std::string dir = args.require("sweep");
  std::printf("%s", (args.has("json") ? sweep_report_json(dir) : sweep_report_markdown(dir)).c_str());
  return 0;
}

const char* const kCommon =
    "  --seeds N --steps N --frames N: a reduced version of the same protocol (defaults: the paper's); --batch N: "
    "requests sampled together\n"
    "  (results do not depend on it); --effort-guidance W: w_e of every request (default: the run's);\n"
    "  --effort-term W: the differentiable effort term's weight, 0..1 (default: the run's); --threads N;\n"
    "  --json prints the result file.";

}  // namespace
EFFORT_COMMAND(
    "eval consistency",
    "metric-to-motion consistency (paper IV-B): Spearman of every region's effort against the scale, and Laban "
    "monotonicity",
    std::string("effort eval consistency --run DIR --out OUT [--seeds 3] [--steps 50] [--frames 120] [--prompts "
                "experiments/eval/prompts.yaml]\n"
                "       [--batch 8] [--threads N] [--json] [--no-plots]\n\n"
                "  Writes OUT/consistency.json and a trend plot per prompt, OUT/trends/NAME.png (paper Fig. 3).\n") +
        kCommon,
    run_consistency_cmd);
EFFORT_COMMAND(
    "eval selectivity",
    "one region's effort scaled, the others at 1: its Spearman rho and the leakage into the other regions",
    std::string(
        "effort eval selectivity --run DIR --out OUT [--seeds 1] [--steps 50] [--frames 120] [--prompts "
        "experiments/eval/prompts.yaml]\n"
        "       [--reference OUT/selectivity-reference.json] [--batch 8] [--threads N] [--json]\n\n"
        "  Reports the elasticity (the slope of log effort on log scale with seed fixed effects; leakage = the other\n"
        "  regions' mean |slope| over the target's, with bootstrap intervals and permutation tests) beside the rank\n"
        "  statistics, the plausibility of the motions, and with --reference the same for real mocap under local "
        "control.\n"
        "  Writes OUT/selectivity.json.\n") +
        kCommon,
    run_selectivity_cmd);
EFFORT_COMMAND(
    "eval selectivity-reference",
    "selectivity of real mocap under purely local control: each clip's target region replays its own motion at the "
    "scales",
    "effort eval selectivity-reference --out OUT [--source ../shared/data/bandai-namco] [--contents "
    "walk,wave-both-hands,punch]\n"
    "       [--per-content 3] [--frames 120] [--preset bandai] [--json]\n\n"
    "  Each clip is measured over its first --frames frames, or fewer where it is shorter at the largest scale.\n"
    "  The leakage that world-space effort implies when nothing but the target's own joints change (regions riding on "
    "it\n"
    "  follow): the floor for `eval selectivity`. Writes OUT/selectivity-reference.json.",
    run_selectivity_reference_cmd);
EFFORT_COMMAND(
    "eval effort-mae",
    "effort metric MAE (paper S2-B1): test clips generated from their own caption, length and effort",
    std::string("effort eval effort-mae --run DIR --out OUT [--split dev|test|comp] [--limit N] [--no-augmented] "
                "[--data DIR] [--seeds 1] [--steps 50]\n"
                "       [--batch 8] [--threads N] [--json]\n\n"
                "  The split is read from the run's data.root (or --data), augmented as in the paper unless "
                "--no-augmented; --limit N takes\n"
                "  N clips evenly spaced over it. Writes OUT/effort-mae.json, with the same errors for "
                "requests at the typical effort.\n") +
        kCommon,
    run_effort_mae_cmd);
EFFORT_COMMAND(
    "eval edit", "edit test clips one region at a time and score what was asked against what stayed",
    std::string("effort eval edit --run DIR --out OUT [--split dev|test|comp] [--data DIR] [--limit 20] [--seeds 1] "
                "[sampling.KEY=VALUE ...] "
                "[--steps 50]\n"
                "       [--regions R,R] [--scale 1.5] [--strength 0.5] [--free-unnamed] [--effort-term W] "
                "[--threads N] [--json]\n\n"
                "  Each clip (real clips of the split, --limit of them evenly spaced) is edited with each "
                "region at --scale times its own\n"
                "  effort, the other regions' latent groups kept (unless --free-unnamed; a root edit frees "
                "the legs that carry it).\n  Writes OUT/edit.json."),
    run_edit_cmd);
EFFORT_COMMAND("eval modulation",
               "body-part modulation (paper IV-C): scenarios S0, S1, S2, S3A, S3B, S30 with stated pass criteria",
               std::string("effort eval modulation --run DIR --out OUT [--seeds 3] [--steps 50] [--frames 120] "
                           "[--batch 8] [--threads N] [--json]\n\n"
                           "  Writes OUT/modulation.json.\n") +
                   kCommon,
               run_modulation_cmd);
EFFORT_COMMAND(
    "eval standard",
    "text-to-motion quality (paper Table S3): FID, FID_k, FID_g, R-precision, MM-Dist, MultiModality and "
    "plausibility beside the effort error and an independent real floor",
    "effort eval standard (--run DIR | --runs DIR,DIR,... | --motions DIR) --evaluator DIR --out OUT [--repeats 20] "
    "[--seeds N] [--samples-per-request N]\n"
    "       [--split dev|test|comp] [--floor-split val|test|train|none] [--floor-draws 20] [--data DIR] [--limit N] "
    "[--augmented]\n"
    "       [--requests own-effort|one-region|caption] [--effort-term W[,W...]] [--effort-guidance W] [--mm-captions "
    "100] [--mm-samples 10]\n"
    "       [--steps 50] [--batch 8] [--threads N] [--json]\n\n"
    "  Generates a motion for every real clip of the split (its caption and length; its own measured effort with\n"
    "  own-effort, one region at x0.7 or x1.3 with one-region) for each of --seeds sampling seeds (default: "
    "--repeats)\n"
    "  and scores them with the evaluator (`effort train-evaluator`) beside the real clips and the run's VAE\n"
    "  reconstructions of them. Repeat r scores seed r mod --seeds with its own R-precision batches (32 clips of\n"
    "  distinct captions) and Diversity pairs (300); intervals are Student-t 95 % over the sampling seeds.\n"
    "  --samples-per-request N pools N seeds' motions of every request into one set, scored whole each repeat.\n"
    "  One generated row per --effort-term value (default 0,1 where the requests name regions). FID_k and FID_g\n"
    "  (kinetic and geometric descriptors of the joints), foot skating, PFC, floor penetration and floating, jerk\n"
    "  and bone-length deviation, and the effort MAE of the named metrics stand beside each row.\n"
    "  The floor: --floor-draws samples of the --floor-split originals, as many as the scored clips, against them.\n"
    "  --runs: several training seeds of one recipe, each run's rows and an aggregate row per generated row\n"
    "  (training_seeds, a Student-t interval over the runs). --motions DIR: any system's motions instead of a run,\n"
    "  NAME.npy (joints T x 22 x 3, metres, Y up, 20 fps; or T x 263 HumanML3D features) and captions.tsv\n"
    "  (NAME<TAB>caption per line), the real clips from the evaluator's data (or --data). Writes OUT/standard.json.",
    run_standard_cmd);
EFFORT_COMMAND(
    "eval calibrate",
    "which metric sees which defect: the real test clips after a ladder of degradations, beside the real floor",
    "effort eval calibrate --evaluator DIR --out OUT [--split dev|test|comp] [--floor-split val] [--floor-draws 20] "
    "[--repeats "
    "3]\n"
    "       [--limit N] [--data DIR] [--threads N] [--json]\n\n"
    "  Scores the real clips exactly like a generated row after: joint noise 0.5 / 1 / 2 / 5 cm, dropped and\n"
    "  duplicated frames 10 / 25 / 50 %, time reversal, frozen parts (left arm, both arms, whole body), slower\n"
    "  x0.85 / x0.7, faster x1.15 / x1.3, left-right mirroring, sliding feet 0.5 / 1 / 2 cm a frame, captions swapped "
    "to another content of the same\n"
    "  style and to another style of the same content, and a lookup generator (a training clip of the same\n"
    "  caption). A check per (metric, family): ordered when the metric gets worse at every level and its strongest\n"
    "  level is past the floor's mean by more than 3 floor sd. Writes OUT/calibration.json.",
    run_calibrate_cmd);
EFFORT_COMMAND("eval report",
               "a sweep's evaluations side by side, or two recipes compared over training seeds (Markdown, or --json)",
               "effort eval report --sweep DIR [--json]\n"
               "effort eval report --compare A/standard.json,B/standard.json[,C/standard.json ...] [--json]\n"
               "       [--chart OUT.png [--labels A,B,...] [--row NAME]]\n\n"
               "  --compare: the generated rows over training seeds of two `eval standard --runs` results, metric\n"
               "  by metric: Welch's t-test over the seeds, and 'separated' only where p < 0.05 and the gap is\n"
               "  larger than the spread of independent real samples (A's floor); else 'not separated at this\n"
               "  sample size', with the seeds per side a test would need. With more files, the first is compared\n"
               "  with each of the others. --chart draws every file's row (--row, the caption-only generated row by\n"
               "  default) per metric: the mean over training seeds with its 95% t-interval over the floor's band.",
               run_report_cmd);
}  // namespace effort::cli
