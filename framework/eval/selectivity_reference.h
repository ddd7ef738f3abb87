#pragma once
// Selectivity of real motion under perfectly local control: what the selectivity protocol would
// measure of a model that changes nothing but the target region's own joints. Each real clip's
// target region replays its own channels at the protocol's scales (warp_regions), everything
// else untouched, and the same first frames of every pace are measured like a generated motion. Because
// effort is measured on world positions, regions riding on the target still follow it: this is
// the leakage the metric itself implies, the floor for a model's.
#include <string>
#include <vector>

#include "framework/data/clip_source.h"
#include "framework/data/prepare.h"
#include "framework/eval/selectivity.h"

namespace effort {

struct SelectivityReferenceOptions {
  std::vector<double> scales = {0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3};
  int frames = 120;  // measured frames at prepare's frame rate (at most; as the protocol's generated motions)
  int min_frames = PrepareOptions{}.min_frames;  // a clip with fewer at its fastest pace is left out
  std::string preset = "bandai";
};

/// One (clip, target region) per clip and region of the built-in grouping, measured over the first
/// `frames` frames or as many as the clip has at the largest scale; a clip with fewer than
/// `min_frames` there is skipped (counted in `*skipped` when given). Throws on a malformed BVH,
/// naming it.
Selectivity real_motion_selectivity(const std::vector<ClipFile>& clips, const SelectivityReferenceOptions& options,
                                    int* skipped = nullptr);

}  // namespace effort
