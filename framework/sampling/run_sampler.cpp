// The run's model and settings, loaded once; generation of one request; decoding and measuring.
#include "framework/sampling/run_sampler.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/phase_timer.h"
#include "framework/core/strings.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"
#include "framework/run/checkpoint_store.h"
#include "framework/run/run_files.h"

namespace fs = std::filesystem;

namespace effort {

RunSampler::RunSampler(const std::string& dir, const std::vector<std::string>& overrides) : dir_(dir) {
  for (const char* f : {"config.yaml", "Mean.npy", "Std.npy", "effort_normalisation.yaml", "latent.yaml"})
    if (!fs::exists(dir + "/" + f))
      throw Error(ErrorCode::kNotFound, dir + "/" + f, "not a trained run folder (missing file)");
  check_run_plugins(dir);
  cfg_ = Config::load(dir + "/config.yaml");
  for (const std::string& o : overrides) {
    if (o.rfind("sampling.", 0) != 0)
      throw Error(ErrorCode::kInvalidArgument, o, "only sampling.* settings can be changed on a trained run");
    cfg_.apply_override(o);
  }
  validate_experiment(cfg_);
  vae_ = build_vae(cfg_);
  CheckpointStore::load_weights(dir + "/vae", *vae_);
  vae_->eval();
  model_ = EffortModel(cfg_, *vae_);
  model_->text().load_extra(dir);
  CheckpointStore::load_weights(dir + "/denoiser", *model_);
  model_->eval();
  norm_ =
      EffortNormaliser::from_yaml(read_file(dir + "/effort_normalisation.yaml"), dir + "/effort_normalisation.yaml");
  mean_ = read_npy(dir + "/Mean.npy");
  std_ = read_npy(dir + "/Std.npy");
  latent_scale_ = YAML::Load(read_file(dir + "/latent.yaml"))["scale"].as<double>();
  skeleton_ = run_skeleton(dir);
  // Targets are read in the normaliser's region order and measured in the grouping's.
  if (norm_.regions != regions().group_names)
    throw Error(ErrorCode::kInvalidArgument, dir + "/effort_normalisation.yaml",
                "regions (" + join(norm_.regions, ", ") + ") are not the " + regions().name + " grouping's (" +
                    join(regions().group_names, ", ") + ")");
  // Read once: requests are checked against these from many threads.
  limits_.frame_multiple = static_cast<int>(vae_->downsample());
  settings_ = SamplingSettings::read(cfg_);
  diffusion_ = DiffusionSettings::read(cfg_);
  distill_ = DistillSettings::read(cfg_);
  limits_.max_steps = std::min(limits_.max_steps, diffusion_.steps);
  if (distill_.student()) {
    if (!cfg_.at("denoiser.guidance_input").as<bool>())
      throw Error(ErrorCode::kInvalidArgument, dir + "/config.yaml",
                  "distill.teacher names a teacher but denoiser.guidance_input is false: not a distilled student");
    // A student samples at the few steps it learned, with the guidance weights it learned.
    limits_.max_steps = std::min(limits_.max_steps, distill_.max_steps);
    limits_.min_guidance = distill_.guidance_min;
    limits_.max_guidance = distill_.guidance_max;
    limits_.max_effort_guidance = 0;
  }
  limits_.default_steps = std::min(limits_.max_steps, settings_.steps);
  limits_.default_guidance = settings_.guidance;
  limits_.default_effort_guidance = settings_.effort_guidance;
  limits_.default_effort_term = settings_.effort_term;
  const std::string range = dir + "/effort_range.yaml";
  if (fs::exists(range)) {
    limits_.max_effort = EffortNormaliser::from_yaml(read_file(range), range);
    if (limits_.max_effort.regions != norm_.regions)
      throw Error(ErrorCode::kInvalidArgument, range,
                  "regions (" + join(limits_.max_effort.regions, ", ") + ") are not the run's (" +
                      join(norm_.regions, ", ") + ")");
  } else {
    log::warn(dir,
              " has no effort_range.yaml (trained before it was written): requests are not checked against its "
              "training data's range");
  }
}

bool RunSampler::same_batch(const SampleRequest& a, const SampleRequest& b) {
  return a.steps == b.steps && a.guidance == b.guidance && a.effort_guidance == b.effort_guidance &&
         a.effort_term == b.effort_term;
}

std::vector<std::string> RunSampler::unknown_words(const std::string& prompt) const {
  return model_->text().unknown_words(prompt);
}

std::vector<std::string> RunSampler::vocabulary() const { return model_->text().vocabulary(); }

SampleResult RunSampler::generate(const SampleRequest& r, const std::function<bool(int, int)>& on_step) {
  auto out = generate_batch({r}, [&](int step, int steps, const std::vector<size_t>& active) {
    return std::vector<bool>(active.size(), !on_step || on_step(step, steps));
  });
  if (!out[0]) throw Error(ErrorCode::kCancelled, "sample", "stopped before the last DDIM step");
  return std::move(*out[0]);
}

SampleResult RunSampler::decoded(const torch::Tensor& latents) {
  phases::Scope phase("decode and measure the result");
  auto f = vae_->decode(latents)[0];  // [T, 263], normalised
  const int64_t frames = f.size(0);
  SampleResult r;
  r.features.shape = {static_cast<size_t>(frames), static_cast<size_t>(hml::kFeatureDim)};
  r.features.data.resize(r.features.size());
  auto fa = f.accessor<float, 2>();
  for (int64_t t = 0; t < frames; ++t)
    for (int64_t d = 0; d < hml::kFeatureDim; ++d)
      r.features.data[t * hml::kFeatureDim + d] = fa[t][d] * std_.data[d] + mean_.data[d];
  r.joints = hml::recover_from_ric(r.features);
  r.measured = compute_effort(r.joints, regions());
  return r;
}

torch::Tensor RunSampler::normalised(const NdArray& features, const std::string& what) const {
  hml::check_features(features, what);
  const int64_t frames = static_cast<int64_t>(features.shape[0]), ds = vae_->downsample();
  if (frames < ds || frames % ds)
    throw Error(ErrorCode::kInvalidArgument, what,
                std::to_string(frames) + " frames: the VAE takes a positive multiple of " + std::to_string(ds));
  auto x = torch::empty({1, frames, hml::kFeatureDim});
  auto xa = x.accessor<float, 3>();
  for (int64_t t = 0; t < frames; ++t)
    for (int64_t d = 0; d < hml::kFeatureDim; ++d)
      xa[0][t][d] = static_cast<float>((features.data[t * hml::kFeatureDim + d] - mean_.data[d]) / std_.data[d]);
  return x;
}

SampleResult RunSampler::reconstruct(const NdArray& features) {
  torch::NoGradGuard ng;
  SampleResult r = decoded(vae_->encode(normalised(features, "reconstruct")).mean);
  r.requested = r.measured;
  return r;
}

}  // namespace effort
