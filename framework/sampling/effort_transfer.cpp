#include "framework/sampling/effort_transfer.h"

#include <algorithm>

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"

namespace effort {

SampleRequest transfer_base(const RunSampler& sampler, const EffortRequest& base, const NdArray& source_features) {
  hml::check_features(source_features, "transfer source");
  const RequestLimits& lim = sampler.limits();
  const int source_frames = static_cast<int>(source_features.shape[0]);
  if (source_frames < 2) throw Error(ErrorCode::kInvalidArgument, "transfer source", "fewer than 2 frames");
  EffortRequest q = base;
  q.regions.clear();
  if (q.frames == 0) q.frames = std::max(lim.min_frames, source_frames / lim.frame_multiple * lim.frame_multiple);
  return resolve_request(q, lim, sampler.normaliser());
}

Transfer plan_transfer(RunSampler& sampler, const EffortRequest& base, const NdArray& source_features,
                       TransferMode mode, const std::string& source_prompt,
                       const std::function<bool(int, int)>& on_step) {
  const RequestLimits& lim = sampler.limits();
  // Resolved once plain: the length that is generated, and the checks of every other field.
  const SampleRequest plain = transfer_base(sampler, base, source_features);
  Transfer t;
  t.source = compute_effort(hml::recover_from_ric(source_features), sampler.regions());
  EffortRequest q = base;
  q.regions.clear();
  q.frames = plain.frames;
  const EffortNormaliser& norm = sampler.normaliser();
  // Per-frame figures, so that a source of another length transfers its intensity, not its total.
  std::vector<PerMetric<float>> rel = norm.relative(t.source);
  if (mode == TransferMode::kRelative) {
    if (source_prompt.empty())
      throw Error(ErrorCode::kInvalidArgument, "--from-prompt",
                  "relative transfer compares the source with its own caption's usual effort: give the source's text");
    EffortRequest sq = q;
    sq.prompt = source_prompt;
    SampleRequest splain = resolve_request(sq, lim, norm);
    t.source_typical = sampler.generate(splain, on_step).measured;
    t.target_typical = sampler.generate(plain, on_step).measured;
    const auto st = norm.relative(*t.source_typical), tt = norm.relative(*t.target_typical);
    for (size_t k = 0; k < rel.size(); ++k)
      for (int m = 0; m < PerMetric<float>::kCount; ++m)
        rel[k][m] = st[k][m] > 0 ? rel[k][m] / st[k][m] * tt[k][m] : 0.0f;
  }
  const EffortTable target = norm.absolute(rel, plain.frames);
  for (size_t k = 0; k < target.regions.size(); ++k) {
    RegionTarget r;
    r.peak = target.regions[k].peak;
    r.collective = target.regions[k].collective;
    q.regions.push_back({norm.regions[k], r});
  }
  t.request = resolve_request(q, lim, norm);
  return t;
}

}  // namespace effort
