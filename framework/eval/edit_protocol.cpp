#include "framework/eval/edit_protocol.h"

#include <cstdio>
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/eval/protocol_command.h"

#include <algorithm>
#include <cmath>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/eval/sampling_protocol.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"
#include "framework/sampling/effort_transfer.h"

namespace effort {

EditEval run_edit_eval(RunSampler& sampler, const EditEvalOptions& o) {
  if (!(o.scale > 0)) throw Error(ErrorCode::kInvalidArgument, "--scale", "must be > 0");
  const Grouping& g = sampler.regions();
  std::vector<int> targets;
  for (const auto& name : o.regions) targets.push_back(g.index(name));
  if (targets.empty())
    for (size_t k = 0; k < g.groups.size(); ++k) targets.push_back(static_cast<int>(k));
  // Real clips only: a speed variant is the same motion again.
  ProtocolClips clips = protocol_clips(sampler, o.split, false, o.data_root, o.limit, "edit");
  const RequestLimits& lim = sampler.limits();
  EditEval out;
  out.split = clips.data->describe();
  out.steps = o.steps, out.seeds = o.seeds, out.scale = o.scale;
  out.strength = o.edit.strength, out.keep_unnamed = o.edit.keep_unnamed;
  std::vector<EditTally> per(targets.size());
  EditTally all;
  log::info("eval edit: ", clips.picked.size(), " clip(s) of ", out.split, " x ", targets.size(), " region(s) x ",
            o.seeds, " seed(s), x", o.scale, " of each region's own effort, strength ", o.edit.strength,
            o.edit.keep_unnamed ? ", unnamed regions kept" : "");
  Progress progress("eval edit", static_cast<long>(clips.picked.size() * targets.size() * o.seeds), "edits");
  for (size_t i : clips.picked) {
    const MotionItem& it = clips.data->item(i);
    const NdArray f = protocol_clip_features(it, lim);
    const Joints input = hml::recover_from_ric(f);
    const EffortTable input_effort = compute_effort(input, g);
    const SampleResult rec = sampler.reconstruct(f);
    const Plausibility rec_plausibility = measure_plausibility(rec.joints, sampler.skeleton(), kEffortFps);
    const EffortTable rec_effort = compute_effort(rec.joints, g);
    ++out.clips;
    for (size_t t = 0; t < targets.size(); ++t) {
      const int k = targets[t];
      std::vector<bool> untouched(g.groups.size(), true);
      untouched[static_cast<size_t>(k)] = false;
      const std::vector<int> others = g.joints_only_in(untouched);
      const double rec_distance = mean_joint_distance(rec.joints, input, others);
      const double rec_local = mean_local_joint_distance(rec.joints, input, others);
      for (int seed = 0; seed < o.seeds; ++seed) {
        EffortRequest q;
        q.prompt = it.captions[0].text;
        q.steps = o.steps;
        q.seed = static_cast<uint64_t>(seed);
        q.effort_term = o.effort_term;
        q.allow_extrapolation = true;  // the clip's own effort, scaled: the test is whether it is delivered
        q.regions.push_back({g.group_names[static_cast<size_t>(k)], RegionTarget{o.scale, {}, {}}});
        const SampleRequest r = sampler.resolve_edit(q, f);
        const SampleResult e = sampler.edit(r, f, o.edit);
        const RegionEffort& want = e.requested.regions[static_cast<size_t>(k)];
        const RegionEffort& got = e.measured.regions[static_cast<size_t>(k)];
        const RegionEffort& own = input_effort.regions[static_cast<size_t>(k)];
        EditRecord rec_edit;
        rec_edit.clip = it.id;
        rec_edit.region = g.group_names[static_cast<size_t>(k)];
        rec_edit.seed = seed;
        rec_edit.peak_asked = want.peak, rec_edit.peak_got = got.peak;
        rec_edit.collective_asked = want.collective, rec_edit.collective_got = got.collective;
        rec_edit.input_peak = own.peak, rec_edit.input_collective = own.collective;
        rec_edit.reconstruction_peak = rec_effort.regions[static_cast<size_t>(k)].peak;
        rec_edit.reconstruction_collective = rec_effort.regions[static_cast<size_t>(k)].collective;
        rec_edit.untouched_m = mean_joint_distance(e.joints, input, others);
        rec_edit.reconstruction_m = rec_distance;
        rec_edit.untouched_local_m = mean_local_joint_distance(e.joints, input, others);
        rec_edit.reconstruction_local_m = rec_local;
        const Plausibility plausibility = measure_plausibility(e.joints, sampler.skeleton(), kEffortFps);
        rec_edit.skate = plausibility.foot_skate, rec_edit.reconstruction_skate = rec_plausibility.foot_skate;
        rec_edit.floating = plausibility.floating, rec_edit.reconstruction_floating = rec_plausibility.floating;
        rec_edit.jerk = plausibility.jerk, rec_edit.reconstruction_jerk = rec_plausibility.jerk;
        per[t].add(rec_edit);
        all.add(rec_edit);
        out.edits.push_back(rec_edit);
        progress.advance();
      }
    }
  }
  progress.finish();
  // Each clip's effort carried onto the next clip's caption (absolute, at the source's length).
  for (size_t c = 0; c < clips.picked.size() && clips.picked.size() > 1; ++c) {
    const MotionItem& src = clips.data->item(clips.picked[c]);
    const MotionItem& dst = clips.data->item(clips.picked[(c + 1) % clips.picked.size()]);
    const NdArray f = protocol_clip_features(src, lim);
    EffortRequest q;
    q.prompt = dst.captions[0].text;
    q.steps = o.steps;
    q.effort_term = o.effort_term;
    q.allow_extrapolation = true;
    const SampleResult r = sampler.generate(plan_transfer(sampler, q, f, TransferMode::kAbsolute).request);
    ++out.transfer.transfers;
    for (size_t k = 0; k < r.measured.regions.size(); ++k) {
      const double pe = relative_error(r.measured.regions[k].peak, r.requested.regions[k].peak);
      const double ce = relative_error(r.measured.regions[k].collective, r.requested.regions[k].collective);
      ++out.transfer.regions;
      out.transfer.peak_error += pe, out.transfer.collective_error += ce;
      out.transfer.peak_within += pe <= EditTally::kPeakBound ? 1 : 0;
      out.transfer.collective_within += ce <= EditTally::kCollectiveBound ? 1 : 0;
    }
  }
  if (out.transfer.regions > 0)
    for (double* v : {&out.transfer.peak_error, &out.transfer.collective_error, &out.transfer.peak_within,
                      &out.transfer.collective_within})
      *v /= out.transfer.regions;
  for (size_t t = 0; t < targets.size(); ++t)
    out.per_region.push_back(per[t].mean(g.group_names[static_cast<size_t>(targets[t])]));
  out.all = all.mean("all");
  return out;
}

namespace {

Schema edit_flags() {
  Schema s;
  common_flag(s, "run");
  common_flag(s, "out");
  common_flag(s, "data");
  common_flag(s, "effort-term");
  s.integer("limit", 20, 0, 1000000, "clips scored, evenly spaced over the split (0: all)");
  text_flag(s, "regions", "R,R: the regions edited (default: every region)");
  number_flag(s, "scale", 1.5, "each edited region at this times its own effort");
  s.integer("seeds", 1, 1, 1000, "sampling seeds");
  common_flag(s, "split");
  integer_flag(s, "steps", 1, 1000, "DDIM steps (default: the run's sampling.steps)");
  number_flag(s, "strength", 0.5, "how far the motion is noised, 0..1");
  common_flag(s, "threads");
  s.boolean("free-unnamed", false, "leave the other regions' latent groups free");
  common_flag(s, "json");
  return s;
}

int run_edit_command(const Args& args) {
  args.require("out");
  RunSampler sampler(args.require("run"), args.positional());
  EditEvalOptions o;
  o.split = split_flag(args, "split", "test");
  o.data_root = args.text("data");
  o.limit = args.integer("limit");
  o.seeds = args.integer("seeds");
  o.steps = args.integer("steps", sampler.limits().default_steps, 1, sampler.limits().max_steps);
  if (args.has("effort-term")) o.effort_term = parse_double(args.get("effort-term"), "--effort-term");
  if (args.has("regions")) o.regions = split(args.get("regions"), ',');
  o.scale = args.number("scale");
  o.edit.strength = args.number("strength");
  check_edit_options(o.edit, "--strength");
  o.edit.keep_unnamed = !args.has("free-unnamed");
  EditEval e = run_edit_eval(sampler, o);
  write_protocol_result(args, "edit", e.to_json());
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

}  // namespace

EFFORT_PROTOCOL_COMMAND("edit", "edit test clips one region at a time and score what was asked against what stayed",
                        "  Each clip (real clips of the split, --limit of them evenly spaced) is edited with each "
                        "region at --scale times its\n"
                        "  own effort, the other regions' latent groups kept (unless --free-unnamed; a root edit frees "
                        "the legs that carry\n"
                        "  it). Writes OUT/edit.json.",
                        edit_flags(), run_edit_command);

}  // namespace effort
