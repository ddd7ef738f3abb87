#include "framework/train/experiment_runner.h"
#include "framework/core/json.h"
#include "framework/diffusion/diffusion_settings.h"
#include "framework/run/checkpoint_store.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>
#include <sstream>
#include <tuple>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/registry.h"
#include "framework/core/resources.h"
#include "framework/core/seeding.h"
#include "framework/core/strings.h"
#include "framework/data/content_speed.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/diffusion/distill_settings.h"
#include "framework/diffusion/noise_schedule.h"
#include "framework/model/effort_model.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"
#include "framework/run/run_files.h"
#include "framework/train/caption_dropout.h"
#include "framework/train/distillation.h"
#include "framework/train/motion_batcher.h"
#include "framework/train/stage_data.h"
#include "framework/train/trainer.h"

namespace fs = std::filesystem;

namespace effort {

namespace {

void train_vae(Config& cfg, const std::string& run_dir, RunData& d, bool resume, TrainSync& sync) {
  auto vae = build_vae(cfg);
  uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  StageBatches stage(cfg, d, static_cast<int>(vae->downsample()), "vae", seed, seed, sync);
  const MotionBatcher& batcher = stage.train;
  const TrainSettings& s = stage.settings;
  const Shard& val = stage.val_shard;
  Trainer trainer(run_dir + "/vae", "vae", s, *vae, sync);
  trainer.run(
      [&](long step, std::map<std::string, double>& parts) {
        Batch b = shard_of(batcher, batcher.plan(s.batch_size, step), sync).batch;
        return vae->loss(b.features, b.mask, &parts, totals_of(b));
      },
      [&] {
        // A small validation set can leave a rank without rows: its share is then zero.
        if (val.end == val.begin) return 0.0;
        return vae->loss(val.batch.features, val.batch.mask, nullptr, totals_of(val.batch)).item<double>();
      },
      resume);
}

/// Returns the denoiser trainer, finished.
std::pair<long, double> train_denoiser(Config& cfg, const std::string& run_dir, RunData& d, bool resume,
                                       TrainSync& sync) {
  auto vae = build_vae(cfg);
  CheckpointStore::load_weights(run_dir + "/vae", *vae);
  vae->eval();
  for (auto& p : vae->parameters()) p.set_requires_grad(false);
  EffortModel model(cfg, *vae);
  if (!sync.writer()) sync.barrier();  // rank 0 fits and saves the vocabulary and the latent scale
  if (fs::exists(run_dir + "/vocab.txt") || !sync.writer()) {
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
  const Grouping& g = SkeletonDef::builtin().effort_regions();
  uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  const int ds = static_cast<int>(vae->downsample());
  StageBatches stage(cfg, d, ds, "denoiser", seed + 7, seed, sync);
  const MotionBatcher& batcher = stage.train;
  const TrainSettings& s = stage.settings;
  const Shard& val = stage.val_shard;

  // Latents are scaled to unit variance, measured once on training batches.
  double scale = 0;
  std::string lp = run_dir + "/latent.yaml";
  if (fs::exists(lp) || !sync.writer()) {
    scale = YAML::Load(read_file(lp))["scale"].as<double>();
  } else {
    torch::NoGradGuard ng;
    MotionBatcher probe(*d.train, g, d.norm, ds, max_frames(cfg), seed + 9);
    std::vector<torch::Tensor> zs;
    for (int i = 0; i < 8; ++i) {
      Batch b = probe.next(32, i);
      auto z = vae->encode(b.features).mean;
      auto m = b.mask.index({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, ds)});
      zs.push_back(z.index({m}));
    }
    scale = 1.0 / torch::cat(zs).std().item<double>();
    char text[96];
    std::snprintf(text, sizeof text, "# Latents are multiplied by this before diffusion.\nscale: %.17g\n", scale);
    write_file_atomic(lp, text);
  }
  if (sync.writer()) sync.barrier();
  const NoiseSchedule sched = DiffusionSettings::read(cfg).noise_schedule();
  const double drop = cfg.at("train.caption_dropout").as<double>();
  const int64_t groups = vae->latent_groups(), channels = vae->latent_channels();

  // This rank's share of the loss over the whole batch: summed over ranks, the whole batch's loss.
  auto loss_of = [&](const Batch& b, const torch::Tensor& t, const torch::Tensor& eps,
                     const std::vector<bool>& dropped) {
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
    for (size_t i = 0; i < b.captions.size(); ++i)
      caps.push_back(dropped[i] ? std::string()
                                : model->conditioning().caption(
                                      b.captions[i], d.speed.speed(b.ids[i], speed[static_cast<int64_t>(i)])));
    auto v = model(zt, t, caps, b.effort, lmask.logical_not());
    auto m = lmask.unsqueeze(-1).unsqueeze(-1).to(v.dtype());
    const double latent_frames = static_cast<double>(b.total_frames / ds);
    return ((v - target).pow(2) * m).sum() / std::max(1.0, latent_frames * static_cast<double>(groups * channels));
  };
  // Timesteps, noise and dropped captions are drawn for the whole batch, then sliced to the rows.
  auto draws = [&](const Shard& sh, at::Generator gen, double drop_p, uint64_t drop_seed) {
    const int64_t n = static_cast<int64_t>(sh.plan.size()), b0 = static_cast<int64_t>(sh.begin),
                  b1 = static_cast<int64_t>(sh.end);
    auto t = torch::randint(0, sched.steps(), {n}, gen, torch::kLong).slice(0, b0, b1);
    auto eps = torch::randn({n, sh.plan.longest / ds, groups, channels}, gen, torch::kFloat32).slice(0, b0, b1);
    std::vector<bool> all = caption_drops(n, drop_p, drop_seed);
    std::vector<bool> dropped(all.begin() + b0, all.begin() + b1);
    return std::make_tuple(t, eps, dropped);
  };

  torch::Tensor val_t, val_eps;
  std::vector<bool> val_kept;
  std::tie(val_t, val_eps, val_kept) = draws(val, at::detail::createCPUGenerator(seed + 12), 0.0, 0);
  Trainer trainer(run_dir + "/denoiser", "denoiser", s, *model, sync);
  trainer.run(
      [&](long step, std::map<std::string, double>& parts) {
        Shard sh = shard_of(batcher, batcher.plan(s.batch_size, step), sync);
        auto [t, eps, dropped] =
            draws(sh, at::detail::createCPUGenerator(mix_seed(seed + 12, static_cast<uint64_t>(step))), drop,
                  mix_seed(seed + 11, static_cast<uint64_t>(step)));
        // This rank's share of the batch's dropped fraction: summed over ranks, the whole batch's.
        parts["captions_dropped"] =
            static_cast<double>(std::count(dropped.begin(), dropped.end(), true)) / static_cast<double>(sh.plan.size());
        return loss_of(sh.batch, t, eps, dropped);
      },
      [&] { return val.end == val.begin ? 0.0 : loss_of(val.batch, val_t, val_eps, val_kept).item<double>(); }, resume);
  return {trainer.step(), trainer.best_val()};
}

/// The distill stage: the trained run's student, distilled into RUN/student with the experiment's
/// distill.*, train.distill.* and sampling.* settings (those of `cfg`, which may differ from the
/// run's own config.yaml under `--stage distill`).
void train_student(const Config& cfg, const std::string& run_dir, bool resume, TrainSync& sync) {
  std::vector<std::string> settings;
  for (const char* section : {"distill", "train.distill", "sampling"})
    for (const auto& kv : cfg.at(section)) {
      const std::string key = kv.first.as<std::string>();
      if (std::string(section) == "distill" && (key == "teacher" || key == "after_training")) continue;
      YAML::Emitter value;
      value << YAML::Flow << kv.second;
      settings.push_back(std::string(section) + "." + key + "=" + value.c_str());
    }
  const std::string student = run_dir + "/student";
  log::info("distill stage: the student of ", run_dir, " into ", student);
  distill_run(student_config(run_dir, settings), student, resume, sync);
}

}  // namespace

void train_experiment(Config cfg, const std::string& run_dir, const std::string& stage, bool resume, TrainSync& sync) {
  if (stage != "all" && stage != "vae" && stage != "denoiser" && stage != "distill")
    throw Error(ErrorCode::kInvalidArgument, "train",
                "--stage must be all, vae, denoiser or distill, got '" + stage + "'");
  const bool distills = DistillSettings::read(cfg).after_training;
  if (stage == "distill" && !distills)
    throw Error(ErrorCode::kConfig, "distill.after_training",
                "--stage distill needs distill.after_training: true (or distil any run with `effort distill`)");
  if (stage == "distill") return train_student(cfg, run_dir, resume, sync);
  std::error_code ec;
  if (sync.writer()) fs::create_directories(run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, run_dir, "cannot create run folder: " + ec.message());
  {
    // What may differ between ranks (threads, rendezvous) is left out of the comparison.
    Config same = cfg;
    same.erase("distributed");
    same.erase("train.threads");
    sync.check_same("the resolved experiment config (with --stage and --resume)",
                    same.dump(false) + "\nstage: " + stage + "\nresume: " + (resume ? "auto" : "no"));
  }
  check_shared_run_folder(run_dir, sync);
  // Built once up front, so that a text encoder that cannot load (CLIP without its weights) fails
  // before the VAE trains, not after.
  if (stage != "vae") Registry<TextEncoder>::instance().create(ConfigNode(cfg, "text"));
  // Seeded after that check, whose random initialisation would otherwise make `--stage vae`
  // train a different VAE than `--stage all` (and break resuming across the two).
  torch::manual_seed(static_cast<uint64_t>(cfg.at("seed").as<long>()));
  RunData d = load_data(cfg, run_dir, sync);
  sync.check_same("the training data (ids and lengths)", dataset_fingerprint(*d.train) + dataset_fingerprint(*d.val));
  if (sync.writer()) write_run_files(cfg, run_dir, *d.train);
  if (stage == "all" || stage == "vae") train_vae(cfg, run_dir, d, resume, sync);
  std::pair<long, double> denoiser{-1, 0};
  if (stage == "all" || stage == "denoiser") denoiser = train_denoiser(cfg, run_dir, d, resume, sync);
  // The resolved config, now with the sizes derived from the VAE and text encoder.
  if (sync.writer()) write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));
  if (stage == "all" && distills) {
    sync.barrier();  // every rank reads the run rank 0 has just written
    train_student(cfg, run_dir, resume, sync);
  }
  if (sync.writer()) {
    // Written last (after the distill stage too): a sweep takes a run with this file as finished
    // and does not train it again.
    // A run with a distill stage is finished once its student is (`--stage all` makes both).
    if (denoiser.first >= 0 && (!distills || stage == "all"))
      write_json_file(run_dir + "/finished.json",
                      {{"denoiser_steps", denoiser.first}, {"best_val", json_number(denoiser.second)}});
    log::info("run written to ", run_dir);
  }
}

}  // namespace effort
