#pragma once
// Loads a trained run directory and generates motions with per-region effort control.
#include <torch/torch.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "framework/core/config.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/diffusion/diffusion_settings.h"
#include "framework/diffusion/distill_settings.h"
#include "framework/model/effort_model.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_request.h"
#include "framework/motion/joints.h"
#include "framework/motion/skeleton.h"
#include "framework/sampling/reference_cache.h"
#include "framework/sampling/sampling_settings.h"
#include "framework/sampling/steering.h"

namespace effort {

struct SampleResult {
  NdArray features;  // (T, 263), unnormalised
  Joints joints;     // (T, 22, 3)
  // What each metric was asked for (`asked`) and its value: under the effort term a held metric's
  // (and a still one's) is the reference motion's, the others' what the request resolved to
  // (framework/sampling/steering.h).
  EffortTable requested, measured;
  AskedTable asked;
  // The prompt's words the run's text encoder does not know (TextEncoder::unknown_words): the
  // model read them as one unknown token, so the motion cannot follow them.
  std::vector<std::string> unknown_words;
};

/// How an edit of a given motion is sampled.
struct EditOptions {
  /// How far the motion's latents are noised before DDIM takes them back: 0 returns the VAE's
  /// reconstruction, 1 samples afresh from the seed's noise (the request's motion, as `sample`).
  double strength = 0.5;
  /// Hold the latent groups of the regions the request does not name at the noised input at
  /// every step, and at the input's latents at the end (latent group g is effort region g);
  /// under the effort term the regions not riding on a freed one are also held at the
  /// reconstruction's effort (the decoder mixes the freed groups into them). An edit naming the
  /// root's region frees the regions holding a foot as well (SkeletonDef::ground_carriers).
  bool keep_unnamed = false;
};

/// An edit and the VAE's reconstruction of its input (encoded once, decoded once for both).
struct EditedMotion {
  SampleResult edited, reconstruction;
};

/// A trained run as a generator: its model and settings (run_sampler.cpp), the reference pass of
/// a batch (reference_pass.cpp), one batched DDIM pass (batched_pass.cpp) and editing (run_edit.cpp).
/// An Error naming `field` unless `e` is in range (strength in [0, 1]): every front end's check.
void check_edit_options(const EditOptions& e, const std::string& field = "strength");

class RunSampler {
 public:
  /// `overrides` ("sampling.key=value") change the run's sampling settings for this sampler
  /// only (a bench compares two of them); any other key is an error.
  explicit RunSampler(const std::string& run_dir, const std::vector<std::string>& overrides = {});
  /// `r` comes from resolve_request against limits(); `on_step(step, steps)` may report
  /// progress, or return false to stop (an Error then).
  SampleResult generate(const SampleRequest& r, const std::function<bool(int, int)>& on_step = {});
  /// After each DDIM step of a batch: which of the requests still sampled (`active`, indices
  /// into the batch) go on; a request dropped here gets no result.
  using BatchProgress = std::function<std::vector<bool>(int step, int steps, const std::vector<size_t>& active)>;
  /// Requests of any prompts, efforts and lengths that share steps and guidance weights, in
  /// one batched pass; each result is the one the request gets alone (same seed, same noise).
  std::vector<std::optional<SampleResult>> generate_batch(const std::vector<SampleRequest>& requests,
                                                          const BatchProgress& progress = {});
  /// The run's VAE reconstruction of unnormalised features (T, 263), T a multiple of its
  /// downsampling: the ceiling of what any latent model of this VAE can generate. `requested`
  /// is the measured effort.
  SampleResult reconstruct(const NdArray& features);
  /// An edit request for the motion `features` (T, 263 unnormalised): `q` as for generate(), its
  /// length the motion's (cut to a multiple of the VAE's downsampling), and each region's effort
  /// relative to the motion's own (a scale of 1.5 asks 1.5 times what the region does in the
  /// input; absolute values stay absolute; what is not named asks the input's own effort).
  SampleRequest resolve_edit(const EffortRequest& q, const NdArray& features) const;
  /// The motion `features` (cut as resolve_edit cuts it) edited toward `r` (from resolve_edit):
  /// encoded, noised to `e.strength`, and denoised by DDIM under `r`, with the effort term where
  /// `r` has it (the metrics not named held at the input's values; with `e.keep_unnamed` their
  /// latent groups are held instead, and the regions not riding on a freed group at the
  /// reconstruction's effort); under the term the edit's foot skating is also pulled under
  /// sampling.edit_skate_ceiling times the reconstruction's.
  SampleResult edit(const SampleRequest& r, const NdArray& features, const EditOptions& e,
                    const std::function<bool(int, int)>& on_step = {});
  /// The same edit, with the input's reconstruction.
  EditedMotion edit_with_reconstruction(const SampleRequest& r, const NdArray& features, const EditOptions& e,
                                        const std::function<bool(int, int)>& on_step = {});
  /// The words of `prompt` this run's text encoder does not know, each once, in order.
  std::vector<std::string> unknown_words(const std::string& prompt) const;
  /// The words it knows (empty for an open vocabulary such as CLIP's).
  std::vector<std::string> vocabulary() const;
  /// What requests to this run are checked against (the run's sampling defaults included).
  const RequestLimits& limits() const { return limits_; }
  /// Whether two requests can share one batched pass (the same steps and guidance weights).
  static bool same_batch(const SampleRequest& a, const SampleRequest& b);
  const EffortNormaliser& normaliser() const { return norm_; }
  /// The run's skeleton (its skeleton.yaml) and effort regions, in which effort is measured.
  const SkeletonDef& skeleton() const { return skeleton_; }
  const Grouping& regions() const { return skeleton_.effort_regions(); }
  const Config& config() const { return cfg_; }
  /// The run's sampling settings (its `sampling:` section, with the overrides given).
  const SamplingSettings& settings() const { return settings_; }
  /// How the run was distilled; student() for a few-step consistency student, which samples at
  /// 1 to max_steps steps with the guidance weight as the model's input.
  const DistillSettings& distillation() const { return distill_; }
  /// The reference motions' effort is remembered (framework/sampling/reference_cache.h); this
  /// forgets it, so the next request samples its reference again.
  void forget_references() { references_.clear(); }
  const std::string& dir() const { return dir_; }

 private:
  // Where an edit starts: the input's latents [T', G, C] (scaled, as diffusion sees them), the
  // steps skipped, and what the edit adds to the request's steering.
  struct EditStart {
    torch::Tensor latents;
    int skip_steps = 0;
    EditSteering steering;
  };
  // One batched DDIM pass; `hold[i]`, where set, is the effort request i's unnamed metrics are
  // held at (framework/sampling/steering.h).
  std::vector<std::optional<SampleResult>> sample_pass(const std::vector<SampleRequest>& requests,
                                                       const BatchProgress& progress,
                                                       const std::vector<std::optional<EffortTable>>& hold,
                                                       const EditStart* edit = nullptr);
  // The model as DDIM sees it, conditioned on each request's caption and effort; `active` (the
  // requests still sampled) is read at each call.
  VelocityModel conditioned_model(const std::vector<SampleRequest>& requests, const torch::Tensor& pad,
                                  const std::vector<size_t>& active);
  // Which latent groups an edit keeps and which metrics it holds (EditSteering's fields but the
  // skating bound).
  EditSteering edit_steering(const SampleRequest& r, bool keep_unnamed) const;
  // Unnormalised features (T, 263) as normalised [1, T, 263], T checked against the VAE.
  torch::Tensor normalised(const NdArray& features, const std::string& what) const;
  // Decoded latents [1, T', G, C] (unscaled) as features, joints and measured effort.
  SampleResult decoded(const torch::Tensor& latents);
  std::string dir_;
  Config cfg_;
  std::shared_ptr<MotionVae> vae_;
  EffortModel model_{nullptr};
  EffortNormaliser norm_;
  SkeletonDef skeleton_;
  NdArray mean_, std_;
  double latent_scale_ = 1;
  SamplingSettings settings_;
  DiffusionSettings diffusion_;
  DistillSettings distill_;
  RequestLimits limits_;
  ReferenceCache references_;
};

}  // namespace effort
