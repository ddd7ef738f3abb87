// Editing a given motion: its request resolved against the motion's own effort, which latent
// groups it keeps and which metrics it holds, and the edit itself (SDEdit from the input's latents).
#include <algorithm>
#include <cmath>
#include <sstream>

#include "framework/core/error.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"
#include "framework/sampling/run_sampler.h"

namespace effort {
namespace {

// The first `frames` rows of (T, 263) features.
NdArray first_rows(const NdArray& f, int frames) {
  NdArray out;
  out.shape = {static_cast<size_t>(frames), static_cast<size_t>(hml::kFeatureDim)};
  out.data.assign(f.data.begin(), f.data.begin() + static_cast<long>(frames) * hml::kFeatureDim);
  return out;
}

// The length an edit works at: the motion's, cut to a multiple of the VAE's downsampling.
int edit_frames(const NdArray& f, const RequestLimits& lim, const std::string& what) {
  hml::check_features(f, what);
  const int frames = static_cast<int>(f.shape[0]) / lim.frame_multiple * lim.frame_multiple;
  if (frames < lim.min_frames || frames > lim.max_frames)
    throw Error(ErrorCode::kInvalidArgument, what,
                std::to_string(f.shape[0]) + " frames: an edit takes " + std::to_string(lim.min_frames) + " to " +
                    std::to_string(lim.max_frames) + " frames at " + std::to_string(kEffortFps) + " fps");
  return frames;
}

}  // namespace

void check_edit_options(const EditOptions& e, const std::string& field) {
  if (!(e.strength >= 0 && e.strength <= 1)) {
    std::ostringstream v;
    v << e.strength;
    throw Error(ErrorCode::kInvalidArgument, field, v.str() + " is outside the allowed range [0, 1]");
  }
}

SampleRequest RunSampler::resolve_edit(const EffortRequest& q, const NdArray& features) const {
  EffortRequest e = q;
  e.frames = edit_frames(features, limits_, "edit");
  e.allow_extrapolation = true;  // checked below, on the scales of the input's own effort
  SampleRequest r = resolve_request(e, limits_, norm_);
  const NdArray cut = first_rows(features, r.frames);
  const auto own = norm_.relative(compute_effort(hml::recover_from_ric(cut), regions()));
  // A scale is of the input's own effort; the overall scale (what no region names) too.
  for (size_t k = 0; k < r.effort.size() && k < own.size(); ++k)
    for (int m = 0; m < PerMetric<float>::kCount; ++m) {
      MetricAsk& a = r.effort.regions[k][m];
      if (a.asked == Asked::kScale || a.asked == Asked::kOverall) a.value *= own[k][m];
      // A scale of nothing asks nothing: left to the model, as a target of 0 always is.
      if (a.asked == Asked::kScale && a.value == 0) a.asked = Asked::kStill;
    }
  if (!q.allow_extrapolation) check_extrapolation(r, limits_, norm_);
  return r;
}

EditSteering RunSampler::edit_steering(const SampleRequest& r, bool keep_unnamed) const {
  const size_t groups = regions().groups.size();
  EditSteering s;
  s.keep_groups.assign(groups, false);
  if (!keep_unnamed) return s;
  // A region neither named nor asked still keeps its latent group.
  for (size_t k = 0; k < groups; ++k)
    s.keep_groups[k] =
        r.effort.regions[k].peak.asked == Asked::kOverall && r.effort.regions[k].collective.asked == Asked::kOverall;
  // The root travels as far as the legs step: an edit of the root's region (faster, slower or
  // still) frees the regions that carry it over the ground, whose feet would otherwise slide
  // with it; under the effort term the skating bound keeps the planted ones planted. The root is
  // joint 0 (a skeleton file with another is refused).
  bool root_freed = false;
  for (size_t k = 0; k < groups; ++k) {
    const auto& members = regions().groups[k];
    root_freed = root_freed || (!s.keep_groups[k] && std::find(members.begin(), members.end(), 0) != members.end());
  }
  const std::vector<bool> carriers = skeleton_.ground_carriers();
  if (root_freed)
    for (size_t c = 0; c < groups; ++c) s.keep_groups[c] = s.keep_groups[c] && !carriers[c];
  // Under the effort term the metrics not named are held. With their groups kept they stay the
  // input's but for what the decoder mixes in from the freed groups: the term could reach a
  // spine's target by moving the root through the spine's group. So only the regions that do not
  // ride on a freed group are held (at the reconstruction's effort, what the kept groups give);
  // those that ride on one (everything on the root, arms and head on the spine) move with it.
  std::vector<bool> carried(groups, false);
  for (size_t k = 0; k < groups; ++k)
    if (!s.keep_groups[k]) {
      carried[k] = true;
      const std::vector<bool> riders = regions().riding_on(static_cast<int>(k), skeleton_.parents);
      for (size_t o = 0; o < groups; ++o) carried[o] = carried[o] || riders[o];
    }
  s.held.resize(groups);
  for (size_t k = 0; k < groups; ++k) s.held[k] = {!carried[k], !carried[k]};
  return s;
}

SampleResult RunSampler::edit(const SampleRequest& r, const NdArray& features, const EditOptions& e,
                              const std::function<bool(int, int)>& on_step) {
  return edit_with_reconstruction(r, features, e, on_step).edited;
}

EditedMotion RunSampler::edit_with_reconstruction(const SampleRequest& r, const NdArray& features, const EditOptions& e,
                                                  const std::function<bool(int, int)>& on_step) {
  check_edit_options(e);
  const int frames = edit_frames(features, limits_, "edit");
  if (r.frames != frames) throw Error(ErrorCode::kInternal, "edit", "the request was not resolved for this motion");
  const int skip = r.steps - static_cast<int>(std::lround(e.strength * r.steps));
  EditedMotion out;
  torch::Tensor latents;
  {
    // Encoded once and decoded once: the reconstruction is what the kept groups give, the
    // feet's contact an edit must not lose, and the floor the outcome is shown against.
    torch::NoGradGuard ng;
    latents = vae_->encode(normalised(first_rows(features, frames), "edit")).mean;  // [1, T', G, C], unscaled
    out.reconstruction = decoded(latents);
    out.reconstruction.requested = out.reconstruction.measured;
  }
  if (skip >= r.steps) {
    // Nothing to denoise: the motion as the VAE gives it back.
    out.edited = out.reconstruction;
    out.edited.asked.assign(r.effort.size(), {Asked::kHeld, Asked::kHeld});
    out.edited.unknown_words = unknown_words(r.prompt);
    return out;
  }
  EditStart start;
  start.latents = (latents[0] * latent_scale_).contiguous();
  start.skip_steps = skip;
  start.steering = edit_steering(r, e.keep_unnamed);
  const bool named = r.effort.names_any(), unnamed = !r.effort.names_all();
  // A reconstruction that does not skate at all still bounds (0 would be no bound), ten times
  // above the 1e-6 m/frame the differentiable speed's smoothing adds. A skeleton without feet has
  // nothing to bound.
  if (r.effort_term > 0 && named && settings_.edit_skate_ceiling > 0 && !skeleton_.feet().empty())
    start.steering.skate_ceiling =
        std::max(1e-5, settings_.edit_skate_ceiling * foot_skate(out.reconstruction.joints, skeleton_));
  // Under the effort term the metrics not named are held at the input's own effort (times the
  // overall scale: the input is this request's reference motion), or with kept groups at the
  // reconstruction's.
  std::vector<std::optional<EffortTable>> hold(1);
  if (r.effort_term > 0 && named && unnamed)
    hold[0] = e.keep_unnamed ? out.reconstruction.measured : norm_.absolute(r.effort, frames);
  if (!e.keep_unnamed) start.steering.held.clear();
  auto sampled = sample_pass(
      {r},
      [&](int step, int steps, const std::vector<size_t>& active) {
        return std::vector<bool>(active.size(), !on_step || on_step(step, steps));
      },
      hold, &start);
  if (!sampled[0]) throw Error(ErrorCode::kCancelled, "edit", "stopped before the last DDIM step");
  out.edited = std::move(*sampled[0]);
  return out;
}

}  // namespace effort
