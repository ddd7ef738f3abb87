#pragma once
// What a user asks of one generated motion, as every front end states it (the CLI's flags, the
// gRPC and HTTP services): a prompt, a length, a seed, sampler settings and per-region effort
// targets. It is validated and resolved in one place, against the run's limits and its effort
// normaliser, into the relative effort vector the sampler takes.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "framework/motion/effort_ask.h"
#include "framework/motion/effort_normaliser.h"

namespace effort {

/// What one region is asked for: a scale of its typical effort (0 = held still), or absolute
/// values (peak in m/frame at 20 fps, collective in m over the whole motion). Targets apply in
/// order, each to the metrics it names: an absolute target with one metric leaves the other as
/// it was (the request's overall scale, or an earlier target's).
struct RegionTarget {
  std::optional<double> scale;
  std::optional<double> peak, collective;
};

/// A request as a client states it; unset fields take the run's defaults.
struct EffortRequest {
  std::string prompt;
  int frames = 0;  // 0: the default length
  uint64_t seed = 0;
  int steps = 0;  // 0: the run's sampling.steps
  std::optional<double> guidance, effort_guidance, effort_term, scale;
  std::vector<std::pair<std::string, RegionTarget>> regions;  // a later entry for a region wins
  bool allow_extrapolation = false;                           // ask beyond the range the run's training data holds
};

/// The bounds a request is checked against and the defaults it falls back on.
struct RequestLimits {
  int min_frames = 8, max_frames = 1000, frame_multiple = 4, default_frames = 120;
  int max_steps = 1000, default_steps = 50;
  double min_guidance = 0, max_guidance = 100, default_guidance = 7.5;
  double max_effort_guidance = 20, default_effort_guidance = 0;
  double max_effort_term = 1, default_effort_term = 0;
  double max_scale = 100;
  size_t max_prompt_bytes = 1000;
  // The largest effort of the run's training motions per region (effort_range.yaml; no regions:
  // not checked). An effort past `extrapolation_margin` times it is refused unless the request
  // allows extrapolation: no body in the data moved like that, and the effort term would deliver it.
  EffortNormaliser max_effort;
  double extrapolation_margin = 1.5;
};

/// A request resolved into what the sampler takes.
struct SampleRequest {
  std::string prompt;
  int frames = 120;  // a multiple of the VAE's downsampling
  uint64_t seed = 0;
  /// Per region and metric, the value relative to typical and how it was asked for: what every
  /// front end (CLI flags, gRPC, HTTP, the studio's moved sliders) and every protocol states as
  /// an EffortRequest, resolved once. The effort term steers the named metrics only
  /// (framework/sampling/steering.h decides the rest).
  EffortAsk effort;
  int steps = 50;
  double guidance = 7.5;
  double effort_guidance = 0;  // w_e of guided_velocity (framework/diffusion/ddim_sampler.h)
  double effort_term = 0;      // weight of the differentiable effort term (framework/sampling/effort_term.h)
};

/// Checks every field (an Error names the field and its allowed range, or the nearest region
/// name) and resolves: frames are rounded up to the multiple first, and absolute targets are
/// converted for that rounded length, which is the length generated and measured.
SampleRequest resolve_request(const EffortRequest& request, const RequestLimits& limits, const EffortNormaliser& norm);

/// An Error naming the region and metric where `r` asks beyond `limits.extrapolation_margin`
/// times the largest effort of the run's training data (resolve_request's check, for a request
/// whose efforts were changed after resolving, as an edit's are).
void check_extrapolation(const SampleRequest& r, const RequestLimits& limits, const EffortNormaliser& norm);

/// True if `s` is valid UTF-8.
bool valid_utf8(const std::string& s);

}  // namespace effort
