#include "framework/train/experiment_runner.h"

#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/registry.h"
#include "framework/core/resources.h"
#include "framework/core/strings.h"
#include "framework/data/content_speed.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/diffusion/noise_schedule.h"
#include "framework/model/effort_model.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"
#include "framework/train/motion_batcher.h"
#include "framework/train/run_files.h"
#include "framework/train/trainer.h"

namespace fs = std::filesystem;

namespace effort {

namespace {

/// Datasets and the effort normaliser of a run.
struct RunData {
  std::unique_ptr<Dataset> train, val;
  EffortNormaliser norm;
  ContentSpeed speed;  // what the adverb baseline's captions are relative to
};

/// The original (not augmented) motions of a dataset, or all of them if it has no originals.
struct Originals : Dataset {
  const Dataset& base;
  std::vector<size_t> idx;
  explicit Originals(const Dataset& b) : base(b) {
    for (size_t i = 0; i < b.size(); ++i)
      if (!is_speed_variant_id(b.item(i).id) && !is_still_copy_id(b.item(i).id)) idx.push_back(i);
    if (idx.empty())
      for (size_t i = 0; i < b.size(); ++i) idx.push_back(i);
  }
  size_t size() const override { return idx.size(); }
  const MotionItem& item(size_t i) const override { return base.item(idx[i]); }
  const NdArray& mean() const override { return base.mean(); }
  const NdArray& std() const override { return base.std(); }
  NdArray joints(size_t i) const override { return base.joints(idx[i]); }
  std::string describe() const override { return base.describe(); }
};

RunData load_data(const Config& cfg, const std::string& run_dir) {
  RunData d;
  d.train = Registry<Dataset>::instance().create(ConfigNode(cfg, "data"));
  log::info("train data: ", d.train->describe());
  Config vc = cfg;
  vc.set("data.split", YAML::Node("val"), Source{"validation"});
  vc.set("data.augmented", YAML::Node(false), Source{"validation"});
  try {
    d.val = Registry<Dataset>::instance().create(ConfigNode(vc, "data"));
  } catch (const Error& e) {
    log::warn("no validation split (", e.what(), "); validating on the training data");
    d.val = Registry<Dataset>::instance().create(ConfigNode(cfg, "data"));
  }
  const Grouping& g = SkeletonDef::builtin().grouping("smpl22_regions");
  Originals originals(*d.train);
  // Both run files are measured on the originals' full-length effort: one pass for the two.
  std::vector<EffortTable> tables;
  auto effort_tables = [&]() -> const std::vector<EffortTable>& {
    if (tables.empty())
      for (size_t i = 0; i < originals.size(); ++i) tables.push_back(compute_effort(hml::recover_from_ric(originals.item(i).features), g));
    return tables;
  };
  std::string np = run_dir + "/effort_normalisation.yaml";
  if (fs::exists(np)) {
    d.norm = EffortNormaliser::from_yaml(read_file(np), np);
  } else {
    d.norm = EffortNormaliser::measure(effort_tables(), g);
    write_file_atomic(np, d.norm.to_yaml());
  }
  std::string sp = run_dir + "/content_speed.yaml";
  if (fs::exists(sp)) {
    d.speed = ContentSpeed::from_yaml(read_file(sp), sp);
  } else {
    std::vector<std::pair<std::string, double>> rel;
    for (size_t i = 0; i < originals.size(); ++i) rel.push_back({originals.item(i).id, d.norm.mean_relative_peak(effort_tables()[i])});
    d.speed = ContentSpeed::measure(rel);
    write_file_atomic(sp, d.speed.to_yaml());
  }
  return d;
}

int max_frames(const Config& cfg) {
  return static_cast<int>(std::min(cfg.at("data.max_frames").as<long>(), cfg.at("train.crop_frames").as<long>()));
}

void train_vae(Config& cfg, const std::string& run_dir, RunData& d, bool resume) {
  auto vae = build_vae(cfg);
  const Grouping& g = SkeletonDef::builtin().grouping("smpl22_regions");
  uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  MotionBatcher batcher(*d.train, g, d.norm, static_cast<int>(vae->downsample()), max_frames(cfg), seed);
  MotionBatcher val_batcher(*d.val, g, d.norm, static_cast<int>(vae->downsample()), max_frames(cfg), seed + 1);
  TrainSettings s = TrainSettings::from(ConfigNode(cfg, "train.vae"));
  Batch val = val_batcher.fixed(std::min<int>(64, static_cast<int>(d.val->size())), seed);
  Trainer trainer(run_dir + "/vae", "vae", s, *vae);
  trainer.set_extra_state([&] { return batcher.rng_state(); }, [&](const std::string& st) { batcher.set_rng_state(st); });
  trainer.run(
      [&](long, std::map<std::string, double>& parts) {
        Batch b = batcher.next(s.batch_size);
        return vae->loss(b.features, b.mask, &parts);
      },
      [&] { return vae->loss(val.features, val.mask).item<double>(); }, resume);
}

void train_denoiser(Config& cfg, const std::string& run_dir, RunData& d, bool resume) {
  auto vae = build_vae(cfg);
  Trainer::load_weights(run_dir + "/vae", *vae);
  vae->eval();
  for (auto& p : vae->parameters()) p.set_requires_grad(false);
  EffortModel model(cfg, *vae);
  if (fs::exists(run_dir + "/vocab.txt")) {
    model->text().load_extra(run_dir);
  } else {
    std::vector<std::string> captions;
    for (size_t i = 0; i < d.train->size(); ++i)
      for (const auto& c : d.train->item(i).captions) captions.push_back(model->conditioning().caption(c.text, 1.0));
    // Whatever words the conditioning adds at other speeds (the adverb baseline's) must be known too.
    for (double speed : {0.7, 0.8, 0.9, 1.1, 1.2, 1.3}) captions.push_back(model->conditioning().caption("", speed));
    model->text().fit(captions);
    model->text().save_extra(run_dir);
  }
  const Grouping& g = SkeletonDef::builtin().grouping("smpl22_regions");
  uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  const int ds = static_cast<int>(vae->downsample());
  MotionBatcher batcher(*d.train, g, d.norm, ds, max_frames(cfg), seed + 7);
  MotionBatcher val_batcher(*d.val, g, d.norm, ds, max_frames(cfg), seed + 8);
  TrainSettings s = TrainSettings::from(ConfigNode(cfg, "train.denoiser"));
  Batch val = val_batcher.fixed(std::min<int>(64, static_cast<int>(d.val->size())), seed);

  // Latents are scaled to unit variance, measured once on training batches.
  double scale = 0;
  std::string lp = run_dir + "/latent.yaml";
  if (fs::exists(lp)) {
    scale = YAML::Load(read_file(lp))["scale"].as<double>();
  } else {
    torch::NoGradGuard ng;
    MotionBatcher probe(*d.train, g, d.norm, ds, max_frames(cfg), seed + 9);
    std::vector<torch::Tensor> zs;
    for (int i = 0; i < 8; ++i) {
      Batch b = probe.next(32);
      auto z = vae->encode(b.features).mean;
      auto m = b.mask.index({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, ds)});
      zs.push_back(z.index({m}));
    }
    scale = 1.0 / torch::cat(zs).std().item<double>();
    write_file_atomic(lp, "# Latents are multiplied by this before diffusion.\nscale: " + std::to_string(scale) + "\n");
  }
  NoiseSchedule sched(static_cast<int>(cfg.at("diffusion.steps").as<long>()), cfg.at("diffusion.beta_start").as<double>(),
                      cfg.at("diffusion.beta_end").as<double>(), cfg.at("diffusion.schedule").as<std::string>());
  const double drop = cfg.at("train.caption_dropout").as<double>();
  std::mt19937_64 drop_rng(seed + 11);

  auto loss_of = [&](const Batch& b, const torch::Tensor& t, const torch::Tensor& eps, bool dropout) {
    torch::Tensor z0;
    {
      torch::NoGradGuard ng;
      z0 = vae->encode(b.features).mean * scale;
    }
    auto lmask = b.mask.index({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, ds)});
    auto zt = sched.add_noise(z0, eps, t);
    auto target = sched.v_target(z0, eps, t);
    std::vector<std::string> caps;
    auto speeds = b.effort.select(2, 0).mean(1);
    auto speed = speeds.accessor<float, 1>();
    for (size_t i = 0; i < b.captions.size(); ++i) {
      std::string c = model->conditioning().caption(b.captions[i], d.speed.speed(b.ids[i], speed[static_cast<int64_t>(i)]));
      if (dropout && std::uniform_real_distribution<double>(0, 1)(drop_rng) < drop) c = "";
      caps.push_back(c);
    }
    auto v = model(zt, t, caps, b.effort, lmask.logical_not());
    auto m = lmask.unsqueeze(-1).unsqueeze(-1).to(v.dtype());
    return ((v - target).pow(2) * m).sum() / (m.sum() * v.size(2) * v.size(3)).clamp_min(1);
  };

  auto gen = at::detail::createCPUGenerator(seed + 12);
  auto val_t = torch::randint(0, sched.steps(), {val.features.size(0)}, gen, torch::kLong);
  auto val_eps = torch::randn({val.features.size(0), val.features.size(1) / ds, vae->latent_groups(), vae->latent_channels()}, gen, torch::kFloat32);
  Trainer trainer(run_dir + "/denoiser", "denoiser", s, *model);
  trainer.set_extra_state([&] { return batcher.rng_state(); }, [&](const std::string& st) { batcher.set_rng_state(st); });
  trainer.run(
      [&](long, std::map<std::string, double>&) {
        Batch b = batcher.next(s.batch_size);
        auto t = torch::randint(0, sched.steps(), {b.features.size(0)}, torch::kLong);
        auto eps = torch::randn({b.features.size(0), b.features.size(1) / ds, vae->latent_groups(), vae->latent_channels()});
        return loss_of(b, t, eps, true);
      },
      [&] { return loss_of(val, val_t, val_eps, false).item<double>(); }, resume);
}

}  // namespace

void train_experiment(Config cfg, const std::string& run_dir, const std::string& stage, bool resume) {
  if (stage != "all" && stage != "vae" && stage != "denoiser")
    throw Error(ErrorCode::kInvalidArgument, "train", "--stage must be all, vae or denoiser, got '" + stage + "'");
  torch::manual_seed(static_cast<uint64_t>(cfg.at("seed").as<long>()));
  std::error_code ec;
  fs::create_directories(run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, run_dir, "cannot create run folder: " + ec.message());
  RunData d = load_data(cfg, run_dir);
  write_run_files(cfg, run_dir, *d.train);
  if (stage == "all" || stage == "vae") train_vae(cfg, run_dir, d, resume);
  if (stage == "all" || stage == "denoiser") train_denoiser(cfg, run_dir, d, resume);
  // The resolved config, now with the sizes derived from the VAE and text encoder.
  write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));
  log::info("run written to ", run_dir);
}

}  // namespace effort
