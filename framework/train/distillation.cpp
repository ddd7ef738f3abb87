#include "framework/train/distillation.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <optional>
#include <tuple>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/plugin_library.h"
#include "framework/core/seeding.h"
#include "framework/diffusion/consistency.h"
#include "framework/diffusion/consistency_loss.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/diffusion/diffusion_settings.h"
#include "framework/diffusion/distill_settings.h"
#include "framework/model/effort_model.h"
#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"
#include "framework/run/checkpoint_store.h"
#include "framework/run/run_files.h"
#include "framework/sampling/effort_term.h"
#include "framework/sampling/sampling_settings.h"
#include "framework/train/stage_data.h"
#include "framework/train/trainer.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

/// What the trainer optimises: the student, and its EMA target beside it, which is saved and
/// restored with every checkpoint and broadcast with the student but never given a gradient.
class DistillPairImpl : public torch::nn::Module {
 public:
  DistillPairImpl(Config& config, const MotionVae& vae) {
    student = register_module("student", EffortModel(config, vae));
    target = register_module("target", EffortModel(config, vae));
  }
  EffortModel student{nullptr}, target{nullptr};
};
TORCH_MODULE(DistillPair);

/// Every parameter and buffer of `from` into `to`'s of the same name and shape (the student has
/// the guidance weight's embedding besides).
void copy_state(torch::nn::Module& from, torch::nn::Module& to, const std::string& what) {
  torch::NoGradGuard no_grad;
  auto params = to.named_parameters(), buffers = to.named_buffers();
  auto copy = [&](const std::string& name, const torch::Tensor& value, bool buffer) {
    torch::Tensor* dst = buffer ? buffers.find(name) : params.find(name);
    if (!dst || dst->sizes() != value.sizes())
      throw Error(ErrorCode::kInvalidArgument, what,
                  "the student has no " + std::string(buffer ? "buffer" : "parameter") + " '" + name +
                      "' of the teacher's shape (a run distilled with other model sizes?)");
    dst->copy_(value);
  };
  for (const auto& p : from.named_parameters()) copy(p.key(), p.value(), false);
  for (const auto& b : from.named_buffers()) copy(b.key(), b.value(), true);
}

/// target <- rate * target + (1 - rate) * online, parameters and buffers alike.
void ema_update(torch::nn::Module& target, torch::nn::Module& online, double rate) {
  torch::NoGradGuard no_grad;
  auto on = online.named_parameters();
  for (auto& p : target.named_parameters()) p.value().mul_(rate).add_(on[p.key()], 1 - rate);
  auto onb = online.named_buffers();
  for (auto& b : target.named_buffers())
    if (b.value().is_floating_point()) b.value().mul_(rate).add_(onb[b.key()], 1 - rate);
}

/// The run files a student shares with its teacher; the VAE folder is copied whole.
void copy_teacher_files(const std::string& teacher, const std::string& run_dir) {
  for (const char* f : {"Mean.npy", "Std.npy", "skeleton.yaml", "baseline_effort.yaml", "effort_normalisation.yaml",
                        "effort_range.yaml", "content_speed.yaml", "latent.yaml", "plugins.yaml"}) {
    const std::string from = teacher + "/" + f;
    if (fs::exists(from)) fs::copy_file(from, run_dir + "/" + f, fs::copy_options::overwrite_existing);
  }
  std::error_code ec;
  if (!fs::exists(run_dir + "/vae/best", ec)) {
    fs::remove_all(run_dir + "/vae", ec);
    fs::copy(teacher + "/vae", run_dir + "/vae", fs::copy_options::recursive, ec);
    if (ec) throw Error(ErrorCode::kIo, teacher + "/vae", "cannot copy the teacher's VAE: " + ec.message());
  }
}

/// Which weights the teacher's denoiser has (its best checkpoint, else the latest), by digest.
void record_teacher(const std::string& teacher, const std::string& run_dir, bool resume) {
  std::string ckpt = teacher + "/denoiser/best";
  if (!fs::exists(ckpt + "/model.pt") && fs::exists(ckpt + ".old/model.pt")) ckpt += ".old";
  if (!fs::exists(ckpt + "/model.pt")) ckpt = CheckpointStore::latest(teacher + "/denoiser");
  const std::string digest = file_sha256(ckpt + "/model.pt"), recorded = run_dir + "/teacher.yaml";
  // A resumed distillation goes on from the weights it started from, or not at all.
  if (resume && fs::exists(recorded)) {
    const std::string before = YAML::Load(read_file(recorded))["sha256"].as<std::string>("");
    if (before != digest)
      throw Error(ErrorCode::kInvalidArgument, recorded,
                  "the teacher's denoiser has changed since this distillation started (sha256 " + before.substr(0, 12) +
                      " then, " + digest.substr(0, 12) +
                      " now): distil into a new folder, or start again with --resume no");
  }
  YAML::Emitter e;
  e << YAML::BeginMap << YAML::Key << "teacher" << YAML::Value << teacher << YAML::Key << "denoiser" << YAML::Value
    << ckpt << YAML::Key << "sha256" << YAML::Value << digest << YAML::EndMap;
  write_file_atomic(
      run_dir + "/teacher.yaml",
      "# The run this one was distilled from, and the weights of its denoiser then.\n" + std::string(e.c_str()) + "\n");
}

}  // namespace

Config student_config(const std::string& teacher_dir, const std::vector<std::string>& overrides) {
  for (const char* f : {"config.yaml", "latent.yaml", "denoiser", "vae"})
    if (!fs::exists(teacher_dir + "/" + f))
      throw Error(ErrorCode::kNotFound, teacher_dir + "/" + f,
                  "not a trained run folder (missing); distil a run that `effort train` finished");
  Config c = Config::load(teacher_dir + "/config.yaml");
  validate_experiment(c);
  if (DistillSettings::read(c).student())
    throw Error(
        ErrorCode::kInvalidArgument, teacher_dir,
        "is itself a distilled student (of " + DistillSettings::read(c).teacher + "): distil from a trained run");
  // The student is the teacher's model: only how it is distilled, sampled and run may change.
  for (const std::string& o : overrides) {
    const std::string key = o.substr(0, o.find('='));
    bool allowed = false;
    for (const char* prefix : {"distill.", "train.distill.", "train.threads", "sampling.", "seed", "distributed."})
      allowed = allowed || key.rfind(prefix, 0) == 0;
    if (!allowed || key == "distill.teacher")
      throw Error(ErrorCode::kInvalidArgument, o,
                  "a distillation may set distill.*, train.distill.*, sampling.*, seed, train.threads and "
                  "distributed.* (the student keeps its teacher's model)");
    c.apply_override(o);
  }
  c.set("distill.teacher", YAML::Node(fs::absolute(teacher_dir).lexically_normal().string()),
        Source{"effort distill --run"});
  c.set("denoiser.guidance_input", YAML::Node(true), Source{"effort distill"});
  c.set("distill.after_training", YAML::Node(false), Source{"effort distill"});  // a student has no student
  validate_experiment(c);
  const DistillSettings d = DistillSettings::read(c);
  const int grid =
      static_cast<int>(consistency_grid(static_cast<int>(c.at("diffusion.steps").as<long>()), d.skip).size());
  if (d.max_steps > grid)
    throw Error(ErrorCode::kConfig, "distill.max_steps",
                std::to_string(d.max_steps) + " is more than the " + std::to_string(grid) +
                    " points of the grid of every distill.skip-th timestep");
  // A student takes no effort guidance: its default is none.
  c.set("sampling.effort_guidance", YAML::Node(0.0), Source{"effort distill"});
  if (c.at("sampling.steps").as<long>() > d.max_steps)
    c.set("sampling.steps", YAML::Node(d.max_steps), Source{"distill.max_steps"});
  const double w = c.at("sampling.guidance").as<double>();
  if (w < d.guidance_min || w > d.guidance_max)
    c.set("sampling.guidance", YAML::Node(std::min(std::max(w, d.guidance_min), d.guidance_max)),
          Source{"distill.guidance_min/max"});
  validate_experiment(c);
  return c;
}

void distill_run(Config cfg, const std::string& run_dir, bool resume, TrainSync& sync) {
  const DistillSettings ds = DistillSettings::read(cfg);
  if (!ds.student()) throw Error(ErrorCode::kInternal, "distill", "the config names no teacher (student_config)");
  const std::string teacher_dir = ds.teacher;
  std::error_code ec;
  if (fs::weakly_canonical(run_dir, ec) == fs::weakly_canonical(teacher_dir, ec))
    throw Error(ErrorCode::kInvalidArgument, run_dir, "is the teacher's own folder: distil into another one");
  if (sync.writer()) fs::create_directories(run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, run_dir, "cannot create run folder: " + ec.message());
  {
    Config same = cfg;
    same.erase("distributed");
    same.erase("train.threads");
    sync.check_same("the resolved distillation config", same.dump(false) + "\nresume: " + (resume ? "auto" : "no"));
  }
  check_shared_run_folder(run_dir, sync);
  if (sync.writer()) {
    // A run resumed with another length (the default fell from 1000 to 250 steps) ends at the
    // new one: say so rather than stop early in silence.
    if (resume && fs::exists(run_dir + "/config.yaml")) {
      const Config before = Config::load(run_dir + "/config.yaml");
      if (before.has("train.distill.steps") &&
          before.at("train.distill.steps").as<long>() != cfg.at("train.distill.steps").as<long>())
        log::warn("distill: ", run_dir,
                  " was started for train.distill.steps=", before.at("train.distill.steps").as<long>(),
                  "; it now ends at ", cfg.at("train.distill.steps").as<long>(),
                  " (set train.distill.steps to go on as before)");
    }
    copy_teacher_files(teacher_dir, run_dir);
    record_teacher(teacher_dir, run_dir, resume);
    write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));
  }
  sync.barrier();
  const uint64_t seed = static_cast<uint64_t>(cfg.at("seed").as<long>());
  torch::manual_seed(seed);
  RunData d = load_data(cfg, run_dir, sync);
  sync.check_same("the training data (ids and lengths)", dataset_fingerprint(*d.train) + dataset_fingerprint(*d.val));

  auto vae = build_vae(cfg);
  CheckpointStore::load_weights(run_dir + "/vae", *vae);
  vae->eval();
  for (auto& p : vae->parameters()) p.set_requires_grad(false);
  Config teacher_cfg = Config::load(teacher_dir + "/config.yaml");
  validate_experiment(teacher_cfg);
  EffortModel teacher(teacher_cfg, *vae);
  teacher->text().load_extra(teacher_dir);
  CheckpointStore::load_weights(teacher_dir + "/denoiser", *teacher);
  teacher->eval();
  for (auto& p : teacher->parameters()) p.set_requires_grad(false);
  DistillPair pair(cfg, *vae);
  for (EffortModel* m : {&pair->student, &pair->target}) {
    (*m)->text().load_extra(teacher_dir);
    copy_state(*teacher, **m, teacher_dir + "/denoiser");
  }
  copy_state(*pair->student, *pair->target, "the target network");
  // The text encoder stays the teacher's: the three networks read one set of token states.
  for (auto& p : pair->student->text().parameters()) p.set_requires_grad(false);
  for (auto& p : pair->target->parameters()) p.set_requires_grad(false);
  if (sync.writer()) pair->student->text().save_extra(run_dir);

  const int ds_frames = static_cast<int>(vae->downsample());
  StageBatches stage(cfg, d, ds_frames, "distill", seed + 31, seed, sync);
  const MotionBatcher& batcher = stage.train;
  const TrainSettings& s = stage.settings;
  const Shard& val = stage.val_shard;
  const double scale = YAML::Load(read_file(run_dir + "/latent.yaml"))["scale"].as<double>();
  const NoiseSchedule sched = DiffusionSettings::read(cfg).noise_schedule();
  const std::vector<int> grid = consistency_grid(sched.steps(), ds.skip);
  const int64_t groups = vae->latent_groups(), channels = vae->latent_channels();

  // The teacher's steps as its sampler takes them with the effort term: every metric of each row
  // steered toward the row's effort condition (the request a training motion answers names it
  // all; a scaled region's is the motion's own times the factor).
  const SkeletonDef skeleton = run_skeleton(run_dir);
  const SamplingSettings sampling = SamplingSettings::read(cfg);
  std::optional<EffortTerm> term;
  if (ds.teacher_effort_term > 0 || ds.effort_loss > 0) {
    if (d.norm.regions != skeleton.effort_regions().group_names || groups == 0)
      throw Error(ErrorCode::kConfig, ds.effort_loss > 0 ? "distill.effort_loss" : "distill.teacher_effort_term",
                  "needs a model conditioned on effort per region of the skeleton's grouping (" + run_dir +
                      "/effort_normalisation.yaml names other regions, or none)");
    term.emplace(*vae, read_npy(run_dir + "/Mean.npy"), read_npy(run_dir + "/Std.npy"), scale,
                 skeleton.effort_regions(), ds.teacher_effort_term, sampling.effort_term_peak_softness);
  }
  // The sampler starts the term after sampling.effort_term_from of its steps: the grid points
  // below (1 - from) of the schedule, and the last step. One Gauss-Newton step at each (the
  // sampler's last step takes EffortTerm::kFinalIterations).
  const double term_below = (1 - sampling.effort_term_from) * sched.steps();
  auto steered_rows = [&](const Batch& b, const torch::Tensor& effort) {
    std::vector<EffortTerm::Row> rows(b.lengths.size());
    auto e = effort.accessor<float, 3>();
    for (size_t i = 0; i < rows.size(); ++i) {
      std::vector<PerMetric<float>> rel(static_cast<size_t>(groups));
      for (int64_t g = 0; g < groups; ++g)
        rel[static_cast<size_t>(g)] = {e[static_cast<int64_t>(i)][g][0], e[static_cast<int64_t>(i)][g][1]};
      rows[i].target = d.norm.absolute(rel, b.lengths[i]);
      rows[i].typical = d.norm.absolute(EffortAsk::overall(static_cast<size_t>(groups), 1), b.lengths[i]);
      rows[i].steered.assign(static_cast<size_t>(groups), {true, true});
      rows[i].latent_frames = b.lengths[i] / ds_frames;
    }
    return rows;
  };

  // Grid points, noise and guidance weights are drawn for the whole batch, then sliced to the rows.
  auto draws = [&](const Shard& sh, at::Generator gen) {
    const int64_t n = static_cast<int64_t>(sh.plan.size()), b0 = static_cast<int64_t>(sh.begin),
                  b1 = static_cast<int64_t>(sh.end);
    auto index = torch::randint(0, static_cast<int64_t>(grid.size()), {n}, gen, torch::kLong);
    auto t = torch::tensor(grid, torch::kLong).index_select(0, index).slice(0, b0, b1);
    auto eps = torch::randn({n, sh.plan.longest / ds_frames, groups, channels}, gen, torch::kFloat32).slice(0, b0, b1);
    auto w = (ds.guidance_min + (ds.guidance_max - ds.guidance_min) * torch::rand({n}, gen)).slice(0, b0, b1);
    // Each row's effort condition times a factor per region: 1, or for scaled_region_rows of
    // them one region's log-uniform factor.
    auto factor = torch::ones({n, std::max<int64_t>(groups, 1)});
    if (ds.scaled_region_rows > 0 && groups > 0) {
      const auto scaled = torch::rand({n}, gen) < ds.scaled_region_rows;
      const auto region = torch::randint(0, groups, {n}, gen, torch::kLong);
      const auto f = torch::exp((2 * torch::rand({n}, gen) - 1) * std::log(ds.region_scale_max));
      factor.scatter_(1, region.unsqueeze(1), torch::where(scaled, f, torch::ones_like(f)).unsqueeze(1));
    }
    return std::make_tuple(t, eps, w, factor.narrow(1, 0, groups).slice(0, b0, b1));
  };

  // This rank's share of the consistency loss over the whole batch.
  auto loss_of = [&](const Batch& b, const torch::Tensor& t, const torch::Tensor& eps, const torch::Tensor& w,
                     const torch::Tensor& factor) {
    pair->target->eval();  // the trainer sets the pair training; the target is a fixed function
    const int64_t n = static_cast<int64_t>(b.captions.size());
    ConsistencyBatch cb;
    cb.mask = b.mask.index({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, ds_frames)});
    const torch::Tensor pad = cb.mask.logical_not();
    const torch::Tensor effort = b.effort * factor.unsqueeze(2);
    TextStates all, text;
    {
      torch::NoGradGuard no_grad;
      cb.z0 = vae->encode(b.features).mean * scale;
      std::vector<std::string> caps;
      auto speed = effort.select(2, 0).mean(1);
      auto sp = speed.accessor<float, 1>();
      for (int64_t i = 0; i < n; ++i)
        caps.push_back(teacher->conditioning().caption(b.captions[static_cast<size_t>(i)],
                                                       d.speed.speed(b.ids[static_cast<size_t>(i)], sp[i])));
      // The captions and the unconditional branch's empty ones encoded together: one padded length.
      caps.insert(caps.end(), static_cast<size_t>(n), std::string());
      all = teacher->text().encode(caps);
      text = {all.states.narrow(0, 0, n), all.pad.narrow(0, 0, n)};
    }
    cb.eps = eps, cb.t = t, cb.w = w;
    cb.normaliser =
        std::max(1.0, static_cast<double>(b.total_frames / ds_frames) * static_cast<double>(groups * channels));
    const torch::Tensor effort2 = torch::cat({effort, effort}), pad2 = torch::cat({pad, pad});
    ConsistencyNetworks nets;
    nets.teacher = [&](const torch::Tensor& zz, const torch::Tensor& tt, const std::vector<Branch>& rows) {
      if (static_cast<int64_t>(rows.size()) != 2 * n || rows.front() != Branch::kConditional ||
          rows.back() != Branch::kNoText)
        throw Error(ErrorCode::kInternal, "distill", "the teacher is asked for its two guidance branches");
      return teacher->forward_encoded(zz, tt, all, effort2, pad2);
    };
    nets.target = [&](const torch::Tensor& z, const torch::Tensor& tt) {
      return pair->target->forward_encoded(z, tt, text, effort, pad, w);
    };
    nets.student = [&](const torch::Tensor& z, const torch::Tensor& tt) {
      return pair->student->forward_encoded(z, tt, text, effort, pad, w);
    };
    std::vector<EffortTerm::Row> rows;
    if (term) rows = steered_rows(b, effort);
    // The student's own estimate against its condition: every metric of every row (a copy, as
    // the teacher's refinement unsteers rows above the term's start).
    std::vector<EffortTerm::Row> all_metrics;
    std::vector<const EffortTerm::Row*> measured;
    if (ds.effort_loss > 0) all_metrics = rows;
    for (const EffortTerm::Row& r : all_metrics) measured.push_back(&r);
    if (ds.effort_loss > 0)
      nets.penalty = [&](const torch::Tensor& online) {
        return ds.effort_loss * term->row_errors(online, measured).sum() / std::max<int64_t>(1, b.total_rows);
      };
    if (ds.teacher_effort_term > 0) {
      nets.refine_x0 = [&](const torch::Tensor& x0, const torch::Tensor& tt) {
        std::vector<const EffortTerm::Row*> steer;
        auto ta = tt.accessor<int64_t, 1>();
        for (size_t i = 0; i < rows.size(); ++i) {
          // As the sampler, which always steers its last step (here: down to t = 0).
          const int64_t ti = ta[static_cast<int64_t>(i)];
          if (static_cast<double>(ti) >= term_below && ti - ds.skip > 0)
            rows[i].steered.assign(static_cast<size_t>(groups), {false, false});
          steer.push_back(&rows[i]);
        }
        return term->refine(x0, steer);
      };
    }
    return consistency_loss(sched, ds, nets, cb);
  };

  torch::Tensor val_t, val_eps, val_w, val_factor;
  std::tie(val_t, val_eps, val_w, val_factor) = draws(val, at::detail::createCPUGenerator(seed + 33));
  Trainer trainer(run_dir + "/distill", "distill", s, *pair, sync);
  trainer.run(
      [&](long step, std::map<std::string, double>&) {
        // The target follows the student as the last optimiser step left it (so a resumed run,
        // whose checkpoint holds both as of that step, goes on exactly as one that never stopped).
        if (step > 0) ema_update(*pair->target, *pair->student, ds.ema);
        Shard sh = shard_of(batcher, batcher.plan(s.batch_size, step), sync);
        auto [t, eps, w, factor] =
            draws(sh, at::detail::createCPUGenerator(mix_seed(seed + 33, static_cast<uint64_t>(step))));
        return loss_of(sh.batch, t, eps, w, factor);
      },
      [&] { return val.end == val.begin ? 0.0 : loss_of(val.batch, val_t, val_eps, val_w, val_factor).item<double>(); },
      resume);

  if (sync.writer()) {
    // The student's weights where every command reads a run's denoiser; no optimiser state goes
    // with them (RUN/distill holds it), so its archive is empty.
    CheckpointStore(run_dir + "/denoiser")
        .save({trainer.step(), trainer.best_val(), trainer.best_val(), "distilled"}, true, 1,
              [&](const std::string& folder) {
                torch::serialize::OutputArchive m;
                pair->student->save(m);
                m.save_to(folder + "/model.pt");
                torch::serialize::OutputArchive none;
                none.save_to(folder + "/optimizer.pt");
              });
    write_file_atomic(run_dir + "/config.yaml", cfg.dump(true));
    write_json_file(
        run_dir + "/finished.json",
        {{"distill_steps", trainer.step()}, {"best_val", json_number(trainer.best_val())}, {"teacher", teacher_dir}});
    log::info("student written to ", run_dir, " (distilled from ", teacher_dir, ")");
  }
}

}  // namespace effort
