#include "framework/eval/effort_mae_protocol.h"

#include <cstdio>
#include "framework/core/json.h"
#include "framework/eval/protocol_command.h"

#include <algorithm>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/registry.h"
#include "framework/data/dataset.h"
#include "framework/eval/sampling_protocol.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/skeleton.h"

namespace effort {

EffortMae run_effort_mae(RunSampler& sampler, const EffortMaeOptions& o) {
  ProtocolClips clips = protocol_clips(sampler, o.split, o.augmented, o.data_root, o.limit, "effort-mae");
  const Dataset* data = clips.data.get();
  const std::vector<size_t>& picked = clips.picked;
  const RequestLimits& lim = sampler.limits();
  const Grouping& grouping = sampler.regions();
  log::info("effort-mae: ", picked.size(), " clip(s) of ", data->describe(), ", ", o.seeds, " seed(s), ",
            sampler_text(sampler, o.steps));
  {
    // The shared options are checked once here: below, a request that fails is one clip's effort
    // beyond the limits, and a bad option would otherwise leave out every clip.
    ProtocolOptions shared;
    shared.frames = lim.default_frames;
    shared.steps = o.steps;
    shared.effort_guidance = o.effort_guidance;
    shared.effort_term = o.effort_term;
    resolve_request(protocol_request("options", shared, 0), lim, sampler.normaliser());
  }
  std::vector<EffortTable> truth;
  std::vector<Plausibility> clip_plausibility;
  int skipped = 0;
  std::vector<SampleRequest> requests;  // per clip and seed: its own effort, then the typical effort
  for (size_t i : picked) {
    const MotionItem& it = data->item(i);
    // The generated length is a multiple of the VAE's downsampling: the clip is measured over
    // the same frames.
    const NdArray f = protocol_clip_features(it, lim);
    const int frames = static_cast<int>(f.shape[0]);
    const Joints clip = hml::recover_from_ric(f);
    EffortTable t = compute_effort(clip, grouping);
    for (int seed = 0; seed < o.seeds; ++seed) {
      ProtocolOptions length;
      length.frames = frames;
      length.steps = o.steps;
      length.effort_guidance = o.effort_guidance;
      length.effort_term = o.effort_term;
      EffortRequest q = protocol_request(it.captions[0].text, length, seed);
      EffortRequest typical = q;
      for (const auto& r : t.regions) {
        RegionTarget target;
        target.peak = r.peak;
        target.collective = r.collective;
        q.regions.push_back({r.name, target});
      }
      try {
        SampleRequest asked = resolve_request(q, lim, sampler.normaliser()),
                      plain = resolve_request(typical, lim, sampler.normaliser());
        truth.push_back(t);
        clip_plausibility.push_back(measure_plausibility(clip, sampler.skeleton()));
        requests.push_back(asked);
        requests.push_back(plain);
      } catch (const Error& e) {
        // A clip whose effort the run cannot be asked for (beyond its limits) is left out, and counted.
        ++skipped;
        log::warn("effort-mae: ", it.id, " left out: ", e.what());
        break;
      }
    }
  }
  if (truth.empty())
    throw Error(ErrorCode::kInvalidArgument, data->describe(), "no clip's effort is within the run's request limits");
  std::vector<EffortTable> asked(truth.size()), plain(truth.size());
  std::vector<Plausibility> asked_plausibility(truth.size()), plain_plausibility(truth.size());
  sample_all(sampler, requests, o.batch, "effort-mae", [&](size_t i, const SampleResult& r) {
    (i % 2 == 0 ? asked : plain)[i / 2] = r.measured;
    (i % 2 == 0 ? asked_plausibility : plain_plausibility)[i / 2] = measure_plausibility(r.joints, sampler.skeleton());
  });
  EffortMae m = effort_mae(truth, asked, plain);
  m.clips_plausibility = mean_plausibility(clip_plausibility);
  m.requested_plausibility = mean_plausibility(asked_plausibility);
  m.typical_plausibility = mean_plausibility(plain_plausibility);
  m.split = data->describe();
  m.clips = static_cast<int>(picked.size()) - skipped;
  m.skipped = skipped;
  return m;
}

namespace {

Schema effort_mae_flags() {
  Schema s;
  common_flag(s, "run");
  common_flag(s, "out");
  common_flag(s, "batch");
  common_flag(s, "data");
  common_flag(s, "effort-guidance");
  common_flag(s, "effort-term");
  s.integer("limit", 0, 0, 1000000, "clips scored, evenly spaced over the split (0: all)");
  s.integer("seeds", 1, 1, 100, "sampling seeds");
  common_flag(s, "split");
  common_flag(s, "steps");
  common_flag(s, "threads");
  common_flag(s, "json");
  s.boolean("no-augmented", false, "the split without speed augmentation");
  return s;
}

int run_effort_mae_command(const Args& args) {
  args.require("out");
  RunSampler sampler(args.require("run"), args.positional());
  EffortMaeOptions o;
  o.split = split_flag(args, "split", "test");
  o.augmented = !args.has("no-augmented");
  o.data_root = args.text("data");
  o.limit = args.integer("limit");
  ProtocolOptions shared = protocol_options(args, sampler);
  o.seeds = shared.seeds;
  o.steps = shared.steps;
  o.batch = shared.batch;
  o.effort_guidance = shared.effort_guidance;
  o.effort_term = shared.effort_term;
  EffortMae m = run_effort_mae(sampler, o);
  write_protocol_result(args, "effort-mae", m.to_json());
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

}  // namespace

EFFORT_PROTOCOL_COMMAND(
    "effort-mae", "effort metric MAE (paper S2-B1): test clips generated from their own caption, length and effort",
    "  The split is read from the run's data.root (or --data), augmented as in the paper unless --no-augmented; "
    "--limit N\n"
    "  takes N clips evenly spaced over it. Writes OUT/effort-mae.json, with the same errors for requests at the "
    "typical\n"
    "  effort.",
    effort_mae_flags(), run_effort_mae_command);

}  // namespace effort
