#include "framework/train/run_sampler.h"

#include <map>

#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/schema.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"
#include "framework/train/trainer.h"

namespace fs = std::filesystem;

namespace effort {

RunSampler::RunSampler(const std::string& dir) : dir_(dir) {
  for (const char* f : {"config.yaml", "Mean.npy", "Std.npy", "effort_normalisation.yaml", "latent.yaml"})
    if (!fs::exists(dir + "/" + f)) throw Error(ErrorCode::kNotFound, dir + "/" + f, "not a trained run folder (missing file)");
  cfg_ = Config::load(dir + "/config.yaml");
  validate_experiment(cfg_);
  vae_ = build_vae(cfg_);
  Trainer::load_weights(dir + "/vae", *vae_);
  vae_->eval();
  model_ = EffortModel(cfg_, *vae_);
  model_->text().load_extra(dir);
  Trainer::load_weights(dir + "/denoiser", *model_);
  model_->eval();
  norm_ = EffortNormaliser::from_yaml(read_file(dir + "/effort_normalisation.yaml"), dir + "/effort_normalisation.yaml");
  mean_ = read_npy(dir + "/Mean.npy");
  std_ = read_npy(dir + "/Std.npy");
  latent_scale_ = YAML::Load(read_file(dir + "/latent.yaml"))["scale"].as<double>();
}

RequestLimits RunSampler::limits() const {
  RequestLimits l;
  l.frame_multiple = static_cast<int>(vae_->downsample());
  l.default_steps = static_cast<int>(cfg_.at("sampling.steps").as<long>());
  l.default_guidance = cfg_.at("sampling.guidance").as<double>();
  l.default_effort_guidance = cfg_.at("sampling.effort_guidance").as<double>();
  return l;
}

SampleResult RunSampler::generate(const SampleRequest& r, const std::function<bool(int, int)>& on_step) {
  const int64_t ds = vae_->downsample(), g = vae_->latent_groups(), c = vae_->latent_channels();
  // resolve_request has checked the user's values; these are the sampler's own invariants.
  if (r.effort.size() != static_cast<size_t>(2 * g) || r.frames % ds != 0 || r.frames < ds)
    throw Error(ErrorCode::kInternal, "sample", "request not resolved against this run's limits");
  const int64_t frames = r.frames, tp = frames / ds;
  torch::NoGradGuard ng;
  auto gen = at::detail::createCPUGenerator(r.seed);
  auto z = torch::randn({1, tp, g, c}, gen, torch::kFloat32);
  auto effort = torch::tensor(r.effort).view({1, g, 2});
  // The speed the adverb baseline phrases is the mean relative peak, as in training.
  double speed = 0;
  for (int64_t k = 0; k < g; ++k) speed += r.effort[2 * k];
  const std::string caption = model_->conditioning().caption(r.prompt, speed / g);
  // The effort guidance's reference: the same request at typical effort (for the adverb
  // baseline, the caption without an adverb).
  const std::string reference_caption = model_->conditioning().caption(r.prompt, 1.0);
  auto reference = torch::ones_like(effort);
  auto pad = torch::zeros({1, tp}, torch::kBool);
  // The conditions are the same at every step: build each pattern of branches once.
  struct Rows {
    TextStates text;
    torch::Tensor effort;
  };
  std::map<std::vector<Branch>, Rows> built;
  VelocityModel vm = [&](const torch::Tensor& zz, const torch::Tensor& t, const std::vector<Branch>& rows) {
    auto it = built.find(rows);
    if (it == built.end()) {
      std::vector<std::string> caps;
      std::vector<torch::Tensor> efforts;
      for (Branch br : rows) {
        caps.push_back(br == Branch::kNoText ? "" : br == Branch::kReferenceEffort ? reference_caption : caption);
        efforts.push_back(br == Branch::kReferenceEffort ? reference : effort);
      }
      it = built.emplace(rows, Rows{model_->text().encode(caps), torch::cat(efforts)}).first;
    }
    return model_->forward_encoded(zz, t, it->second.text, it->second.effort, pad.expand({zz.size(0), tp}));
  };
  NoiseSchedule sched(static_cast<int>(cfg_.at("diffusion.steps").as<long>()), cfg_.at("diffusion.beta_start").as<double>(),
                      cfg_.at("diffusion.beta_end").as<double>(), cfg_.at("diffusion.schedule").as<std::string>());
  DdimOptions opt;
  opt.steps = r.steps;
  opt.guidance = r.guidance;
  opt.effort_guidance = r.effort_guidance;
  opt.on_step = on_step;
  auto z0 = ddim_sample(sched, vm, z, opt) / latent_scale_;
  auto f = vae_->decode(z0)[0];  // [T, 263], normalised
  SampleResult out;
  out.features.shape = {static_cast<size_t>(frames), static_cast<size_t>(hml::kFeatureDim)};
  out.features.data.resize(out.features.size());
  auto fa = f.accessor<float, 2>();
  for (int64_t t = 0; t < frames; ++t)
    for (int64_t d = 0; d < hml::kFeatureDim; ++d)
      out.features.data[t * hml::kFeatureDim + d] = fa[t][d] * std_.data[d] + mean_.data[d];
  out.joints = hml::recover_from_ric(out.features);
  const Grouping& grouping = SkeletonDef::builtin().grouping("smpl22_regions");
  out.measured = compute_effort(out.joints, grouping);
  out.requested = norm_.absolute(r.effort, static_cast<int>(frames));
  return out;
}

}  // namespace effort
