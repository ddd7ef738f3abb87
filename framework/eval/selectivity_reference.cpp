#include "framework/eval/selectivity_reference.h"

#include <algorithm>

#include "framework/core/error.h"
#include "framework/data/prepare.h"
#include "framework/eval/protocol_registry.h"
#include "framework/motion/bvh.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/region_hold.h"
#include "framework/motion/region_tree.h"
#include "framework/motion/region_warp.h"
#include "framework/motion/retarget.h"
#include "framework/motion/speed_augment.h"

namespace effort {

Selectivity real_motion_selectivity(const std::vector<ClipFile>& clips, const SelectivityReferenceOptions& o,
                                    int* skipped) {
  if (o.scales.size() < 2)
    throw Error(ErrorCode::kInvalidArgument, "selectivity reference", "needs at least two scales");
  for (double s : o.scales)
    if (!(s >= 0.25 && s <= 4))
      throw Error(ErrorCode::kInvalidArgument, "selectivity reference",
                  "scales must be in [0.25, 4], got " + std::to_string(s));
  if (o.min_frames < 2 || o.frames < o.min_frames)
    throw Error(
        ErrorCode::kInvalidArgument, "selectivity reference",
        "need 2 <= min frames <= --frames, got " + std::to_string(o.min_frames) + ", " + std::to_string(o.frames));
  const SkeletonDef& sk = SkeletonDef::builtin();
  const Grouping& g = sk.effort_regions();
  const auto carried = carried_regions(sk, g);
  const std::string preset = preset_yaml(o.preset);
  std::vector<SelectivityTarget> targets;
  std::vector<Plausibility> plausibility;
  int short_clips = 0;
  for (const auto& clip : clips) {
    Bvh bvh = parse_bvh(clip.text, clip.origin + ":" + clip.name);
    RetargetMap map = RetargetMap::resolve(preset, o.preset, sk, bvh);
    auto owners = bvh_region_owners(bvh, map, g);
    const EvalPrompt prompt{clip.name, labels_from_name(clip.name).content};
    // Every pace of every target, then one window for all: the first `frames` frames, or fewer
    // where the clip at its fastest pace is shorter (the generated motions' length is a choice,
    // and most real clips are shorter than 120 frames at x1.3).
    std::vector<std::vector<Joints>> warped(g.groups.size());
    int shortest = o.frames + 1;
    for (size_t target = 0; target < g.groups.size(); ++target)
      for (double s : o.scales) {
        std::vector<double> pace(g.groups.size(), 1.0);
        pace[target] = s;
        warped[target].push_back(
            resample(map.apply(warp_regions(bvh, owners, pace).forward_kinematics()), bvh.fps(), PrepareOptions{}.fps));
        shortest = std::min(shortest, warped[target].back().frames);
      }
    if (shortest - 1 < o.min_frames) {
      ++short_clips;
      continue;
    }
    // Measured as prepare and the sampler measure: n + 1 positions -> n feature frames ->
    // recover_from_ric's n frames (on the reference skeleton).
    std::vector<std::vector<EvalSample>> by_target(g.groups.size());
    for (size_t target = 0; target < g.groups.size(); ++target)
      for (size_t k = 0; k < o.scales.size(); ++k) {
        hml::Features f = hml::extract_features(warped[target][k].slice(0, shortest), sk);
        const Joints j = hml::recover_from_ric(f.features, sk.num_joints());
        by_target[target].push_back({o.scales[k], 0, compute_effort(j, g), {}});
        plausibility.push_back(measure_plausibility(j, sk));
      }
    for (size_t target = 0; target < g.groups.size(); ++target)
      targets.push_back(selectivity_target(prompt, target, by_target[target], carried[target]));
  }
  if (skipped) *skipped = short_clips;
  Selectivity s = summarise_selectivity(std::move(targets));
  s.plausibility = mean_plausibility(plausibility);
  s.has_plausibility = !plausibility.empty();
  return s;
}

EFFORT_PROTOCOL((ProtocolInfo{"selectivity-reference", false, {}, {}}));

}  // namespace effort
