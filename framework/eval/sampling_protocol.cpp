#include "framework/eval/sampling_protocol.h"

#include <algorithm>

#include "framework/core/error.h"
#include "framework/core/progress.h"
#include "framework/core/registry.h"
#include "framework/core/strings.h"

namespace effort {

int protocol_steps(const Args& args, const RunSampler& sampler) {
  const int most = sampler.limits().max_steps;
  return args.has("steps") ? static_cast<int>(args.integer("steps", 1, most))
                           : std::min(static_cast<int>(args.integer("steps")), most);
}

std::string sampler_text(const RunSampler& sampler, int steps) {
  return (sampler.distillation().student() ? "consistency " : "DDIM ") + std::to_string(steps);
}

ProtocolOptions protocol_options(const Args& args, const RunSampler& sampler) {
  ProtocolOptions o;
  o.seeds = args.integer("seeds");
  o.steps = protocol_steps(args, sampler);
  if (args.declares("frames"))
    o.frames = args.integer("frames", sampler.limits().min_frames, sampler.limits().max_frames);
  if (args.declares("batch")) o.batch = args.integer("batch");
  // Checked against the run's limit by the request validator, like every other request field.
  if (args.has("effort-guidance")) o.effort_guidance = parse_double(args.get("effort-guidance"), "--effort-guidance");
  if (args.has("effort-term")) o.effort_term = parse_double(args.get("effort-term"), "--effort-term");
  return o;
}

EffortRequest protocol_request(const std::string& prompt, const ProtocolOptions& o, int seed) {
  EffortRequest q;
  q.prompt = prompt;
  q.frames = o.frames;
  q.steps = o.steps;
  q.seed = static_cast<uint64_t>(seed);
  q.effort_guidance = o.effort_guidance;
  q.effort_term = o.effort_term;
  // Protocols ask what the paper asks (S2's atypical arm, test clips' own effort): the range
  // guard is for users, and it must not change what a protocol measures.
  q.allow_extrapolation = true;
  return q;
}

ProtocolClips protocol_clips(const RunSampler& sampler, const std::string& split, bool augmented,
                             const std::string& data_root, int limit, const std::string& label) {
  Config cfg = sampler.config();
  cfg.set("data.split", YAML::Node(split), Source{label});
  cfg.set("data.augmented", YAML::Node(augmented), Source{label});
  // The paper's test split is augmented by speed variants; region-warped copies exist only in data
  // prepared for issue 12, and scoring them would make runs on that data incomparable with the rest.
  cfg.set("data.warped", YAML::Node(false), Source{label});
  if (!data_root.empty()) cfg.set("data.root", YAML::Node(data_root), Source{label});
  ProtocolClips out;
  out.data = Registry<Dataset>::instance().create(ConfigNode(cfg, "data"));
  const RequestLimits& lim = sampler.limits();
  std::vector<size_t> usable;
  for (size_t i = 0; i < out.data->size(); ++i) {
    const MotionItem& it = out.data->item(i);
    if (it.captions.empty() || it.captions[0].text.empty()) continue;
    if (it.frames() / lim.frame_multiple * lim.frame_multiple < lim.min_frames) continue;
    usable.push_back(i);
  }
  if (usable.empty())
    throw Error(ErrorCode::kNotFound, out.data->describe(),
                "no clip with a caption and at least " + std::to_string(lim.min_frames) + " frames");
  if (limit > 0 && static_cast<size_t>(limit) < usable.size()) {
    for (int k = 0; k < limit; ++k)
      out.picked.push_back(usable[static_cast<size_t>(k) * usable.size() / static_cast<size_t>(limit)]);
  } else {
    out.picked = usable;
  }
  return out;
}

NdArray protocol_clip_features(const MotionItem& clip, const RequestLimits& lim) {
  const int frames = std::min(lim.max_frames, clip.frames() / lim.frame_multiple * lim.frame_multiple);
  NdArray f = clip.features;
  f.shape[0] = static_cast<size_t>(frames);
  f.data.resize(static_cast<size_t>(frames) * f.shape[1]);
  return f;
}

void sample_all(RunSampler& sampler, const std::vector<SampleRequest>& requests, int batch, const std::string& label,
                const std::function<void(size_t, const SampleResult&)>& on_result) {
  const size_t step = static_cast<size_t>(std::max(1, batch));
  Progress progress(label, static_cast<long>(requests.size()), "motions");
  for (size_t b = 0; b < requests.size();) {
    // One pass shares steps and guidance: a batch is cut where they change.
    size_t e = b + 1;
    while (e < requests.size() && e < b + step && RunSampler::same_batch(requests[b], requests[e])) ++e;
    std::vector<SampleRequest> chunk(requests.begin() + static_cast<long>(b), requests.begin() + static_cast<long>(e));
    auto results = sampler.generate_batch(chunk);
    if (results.size() != chunk.size())
      throw Error(ErrorCode::kInternal, label,
                  "the sampler returned " + std::to_string(results.size()) + " results for " +
                      std::to_string(chunk.size()) + " requests");
    for (size_t k = 0; k < results.size(); ++k) {
      if (!results[k])
        throw Error(ErrorCode::kInternal, label, "the sampler returned no result for request " + std::to_string(b + k));
      on_result(b + k, *results[k]);
    }
    progress.advance(static_cast<long>(results.size()));
    b = e;
  }
  progress.finish();
}

}  // namespace effort
