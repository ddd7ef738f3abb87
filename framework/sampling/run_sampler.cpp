#include "framework/sampling/run_sampler.h"
#include "framework/run/checkpoint_store.h"
#include "framework/run/run_files.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>

#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/phase_timer.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/plausibility.h"
#include "framework/motion/skeleton.h"
#include "framework/sampling/effort_term.h"
#include "framework/sampling/reference_cache.h"

namespace fs = std::filesystem;

namespace effort {

RunSampler::RunSampler(const std::string& dir, const std::vector<std::string>& overrides) : dir_(dir) {
  for (const char* f : {"config.yaml", "Mean.npy", "Std.npy", "effort_normalisation.yaml", "latent.yaml"})
    if (!fs::exists(dir + "/" + f))
      throw Error(ErrorCode::kNotFound, dir + "/" + f, "not a trained run folder (missing file)");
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
  limits_.max_steps = static_cast<int>(std::min<long>(limits_.max_steps, cfg_.at("diffusion.steps").as<long>()));
  limits_.default_steps = static_cast<int>(std::min<long>(limits_.max_steps, cfg_.at("sampling.steps").as<long>()));
  limits_.default_guidance = cfg_.at("sampling.guidance").as<double>();
  limits_.default_effort_guidance = cfg_.at("sampling.effort_guidance").as<double>();
  limits_.default_effort_term = cfg_.at("sampling.effort_term").as<double>();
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

std::vector<std::optional<SampleResult>> RunSampler::generate_batch(const std::vector<SampleRequest>& rs,
                                                                    const BatchProgress& progress) {
  // Under the effort term, a request that names some metrics holds the others at what its
  // motion has without the named targets: the same seed, noise, length and global scale,
  // sampled first (once for requests that share it, and never where this sampler has sampled
  // that plain motion before: references_ remembers its effort). So one region's request leaves the other
  // regions as they were, rather than as the model's habit of moving the body together makes them.
  std::vector<SampleRequest> references;
  std::vector<size_t> reference_of(rs.size(), SIZE_MAX);
  for (size_t i = 0; i < rs.size(); ++i) {
    const SampleRequest& r = rs[i];
    size_t named = 0, first_unnamed = r.steered.size();
    for (size_t k = 0; k < r.steered.size(); ++k) {
      if (r.steered[k])
        ++named;
      else if (first_unnamed == r.steered.size())
        first_unnamed = k;
    }
    if (r.effort_term <= 0 || named == 0 || first_unnamed == r.steered.size()) continue;
    SampleRequest q = r;
    q.effort_term = 0;
    for (size_t k = 0; k < q.steered.size(); ++k)
      if (q.steered[k]) q.effort[k] = r.effort[first_unnamed];  // the global scale
    q.steered.assign(q.steered.size(), false);
    for (size_t j = 0; j < references.size() && reference_of[i] == SIZE_MAX; ++j) {
      const SampleRequest& o = references[j];
      if (o.prompt == q.prompt && o.seed == q.seed && o.frames == q.frames && o.effort == q.effort) reference_of[i] = j;
    }
    if (reference_of[i] == SIZE_MAX) {
      reference_of[i] = references.size();
      references.push_back(q);
    }
  }
  // Plain motions sampled here become references for later requests.
  auto remember_plain = [&](const std::vector<SampleRequest>& asked,
                            const std::vector<std::optional<SampleResult>>& got) {
    for (size_t i = 0; i < asked.size(); ++i)
      if (got[i] && ReferenceCache::is_plain(asked[i])) references_.put(asked[i], got[i]->measured);
  };
  if (references.empty()) {
    auto out = sample_pass(rs, progress, {});
    remember_plain(rs, out);
    return out;
  }
  std::vector<std::optional<EffortTable>> held(references.size());
  std::vector<SampleRequest> missing;
  std::vector<size_t> missing_of;  // the reference each missing one is
  for (size_t j = 0; j < references.size(); ++j) {
    held[j] = references_.find(references[j]);
    if (!held[j]) missing.push_back(references[j]), missing_of.push_back(j);
  }
  // Progress covers both passes, scaled to the requests' own steps: a step of either pass is
  // half a step of the request (with every reference remembered, there is one pass).
  const int steps_total = rs[0].steps;
  const bool two_passes = !missing.empty();
  auto scaled = [&](int done) { return two_passes ? (done + 1) / 2 : done; };
  std::vector<std::vector<size_t>> users(references.size());
  for (size_t i = 0; i < rs.size(); ++i)
    if (reference_of[i] != SIZE_MAX) users[reference_of[i]].push_back(i);
  std::vector<bool> dropped(rs.size(), false);
  // Asks `progress` about the requests in `asked` (not dropped), and marks those it drops.
  auto ask = [&](int done, const std::vector<size_t>& asked) {
    if (!progress || asked.empty()) return;
    std::vector<bool> go = progress(scaled(done), steps_total, asked);
    if (go.size() != asked.size())
      throw Error(ErrorCode::kInternal, "sample", "batch progress returned the wrong size");
    for (size_t a = 0; a < asked.size(); ++a)
      if (!go[a]) dropped[asked[a]] = true;
  };
  if (two_passes) {
    phases::Scope reference_phase("reference pass (the request without its named targets)");
    auto sampled = sample_pass(missing,
                               [&](int step, int, const std::vector<size_t>& active) {
                                 // A reference goes on while any request that needs it does; the requests without one
                                 // (or with a remembered one) are asked too, so that they can be stopped while they
                                 // wait.
                                 std::vector<size_t> asked;
                                 for (size_t m : active)
                                   for (size_t i : users[missing_of[m]])
                                     if (!dropped[i]) asked.push_back(i);
                                 for (size_t i = 0; i < rs.size(); ++i)
                                   if ((reference_of[i] == SIZE_MAX || held[reference_of[i]]) && !dropped[i])
                                     asked.push_back(i);
                                 std::sort(asked.begin(), asked.end());
                                 ask(step, asked);
                                 std::vector<bool> keep(active.size(), false);
                                 for (size_t m = 0; m < active.size(); ++m)
                                   for (size_t i : users[missing_of[active[m]]]) keep[m] = keep[m] || !dropped[i];
                                 return keep;
                               },
                               {});
    for (size_t m = 0; m < missing.size(); ++m)
      if (sampled[m]) {
        held[missing_of[m]] = sampled[m]->measured;
        references_.put(missing[m], sampled[m]->measured);
      }
  }
  // The main pass samples only the requests still wanted, each with its reference's effort.
  std::vector<size_t> still;
  for (size_t i = 0; i < rs.size(); ++i) {
    if (reference_of[i] != SIZE_MAX && !held[reference_of[i]]) dropped[i] = true;
    if (!dropped[i]) still.push_back(i);
  }
  std::vector<std::optional<SampleResult>> out(rs.size());
  if (still.empty()) return out;
  std::vector<SampleRequest> main;
  std::vector<std::optional<EffortTable>> hold;
  for (size_t i : still) {
    main.push_back(rs[i]);
    hold.push_back(reference_of[i] == SIZE_MAX ? std::nullopt : held[reference_of[i]]);
  }
  auto results = sample_pass(
      main,
      [&](int step, int, const std::vector<size_t>& active) {
        std::vector<size_t> asked;
        for (size_t j : active) asked.push_back(still[j]);
        ask(two_passes ? steps_total + step : step, asked);
        std::vector<bool> keep(active.size());
        for (size_t j = 0; j < active.size(); ++j) keep[j] = !dropped[still[active[j]]];
        return keep;
      },
      hold);
  remember_plain(main, results);
  for (size_t j = 0; j < still.size(); ++j) out[still[j]] = std::move(results[j]);
  return out;
}

std::vector<std::optional<SampleResult>> RunSampler::sample_pass(const std::vector<SampleRequest>& rs,
                                                                 const BatchProgress& progress,
                                                                 const std::vector<std::optional<EffortTable>>& hold,
                                                                 const EditStart* edit) {
  const int64_t ds = vae_->downsample(), g = vae_->latent_groups(), c = vae_->latent_channels();
  const int64_t n = static_cast<int64_t>(rs.size());
  if (rs.empty()) return {};
  std::vector<int64_t> tps;
  for (const auto& r : rs) {
    // resolve_request has checked the user's values; these are the sampler's own invariants.
    if (r.effort.size() != static_cast<size_t>(2 * g) || r.frames % ds != 0 || r.frames < ds)
      throw Error(ErrorCode::kInternal, "sample", "request not resolved against this run's limits");
    if (!same_batch(r, rs[0]))
      throw Error(ErrorCode::kInternal, "sample", "a batch must share steps and guidance weights");
    tps.push_back(r.frames / ds);
  }
  const int64_t tmax = *std::max_element(tps.begin(), tps.end());
  torch::NoGradGuard ng;
  // Each request's noise comes from its own seed, so batching does not change it; shorter
  // requests are padded (masked as keys in temporal attention, cut off before decoding).
  auto z = torch::zeros({n, tmax, g, c});
  auto pad = torch::zeros({n, tmax}, torch::kBool);
  std::vector<torch::Tensor> efforts;
  std::vector<std::string> captions, reference_captions;
  for (int64_t i = 0; i < n; ++i) {
    const SampleRequest& r = rs[static_cast<size_t>(i)];
    auto gen = at::detail::createCPUGenerator(r.seed);
    z[i].narrow(0, 0, tps[i]).copy_(torch::randn({1, tps[i], g, c}, gen, torch::kFloat32)[0]);
    pad[i].narrow(0, tps[i], tmax - tps[i]).fill_(true);
    efforts.push_back(torch::tensor(r.effort).view({1, g, 2}));
    // The speed the adverb baseline phrases is the mean relative peak, as in training.
    double speed = 0;
    for (int64_t k = 0; k < g; ++k) speed += r.effort[2 * k];
    captions.push_back(model_->conditioning().caption(r.prompt, speed / g));
    // The effort guidance's reference: the same request at typical effort (for the adverb
    // baseline, the caption without an adverb).
    reference_captions.push_back(model_->conditioning().caption(r.prompt, 1.0));
  }
  auto reference = torch::ones({1, g, 2});
  std::vector<size_t> active(rs.size());
  for (size_t i = 0; i < active.size(); ++i) active[i] = i;
  // The conditions are the same at every step: build each pattern of branches once per set of
  // requests still sampled.
  struct Rows {
    TextStates text;
    torch::Tensor effort, pad;
  };
  std::map<std::pair<std::vector<Branch>, std::vector<size_t>>, Rows> built;
  VelocityModel vm = [&](const torch::Tensor& zz, const torch::Tensor& t, const std::vector<Branch>& rows) {
    auto key = std::make_pair(rows, active);
    auto it = built.find(key);
    if (it == built.end()) {
      std::vector<std::string> caps;
      std::vector<torch::Tensor> eff;
      std::vector<int64_t> which;
      for (size_t j = 0; j < rows.size(); ++j) {
        const size_t i = active[j % active.size()];
        caps.push_back(rows[j] == Branch::kNoText            ? ""
                       : rows[j] == Branch::kReferenceEffort ? reference_captions[i]
                                                             : captions[i]);
        eff.push_back(rows[j] == Branch::kReferenceEffort ? reference : efforts[i]);
        which.push_back(static_cast<int64_t>(i));
      }
      it = built
               .emplace(key, Rows{model_->text().encode(caps), torch::cat(eff),
                                  pad.index_select(0, torch::tensor(which, torch::kLong))})
               .first;
    }
    phases::Scope phase("denoiser forward (all guidance branches)");
    return model_->forward_encoded(zz, t, it->second.text, it->second.effort, it->second.pad);
  };
  auto report = [&](int step, int steps) {
    std::vector<bool> keep = progress ? progress(step, steps, active) : std::vector<bool>(active.size(), true);
    if (keep.size() != active.size())
      throw Error(ErrorCode::kInternal, "sample", "batch progress returned the wrong size");
    std::vector<size_t> still;
    for (size_t j = 0; j < active.size(); ++j)
      if (keep[j]) still.push_back(active[j]);
    active = still;
    return keep;
  };
  NoiseSchedule sched(static_cast<int>(cfg_.at("diffusion.steps").as<long>()),
                      cfg_.at("diffusion.beta_start").as<double>(), cfg_.at("diffusion.beta_end").as<double>(),
                      cfg_.at("diffusion.schedule").as<std::string>());
  DdimOptions opt;
  opt.steps = rs[0].steps;
  opt.guidance = rs[0].guidance;
  opt.effort_guidance = rs[0].effort_guidance;
  opt.keep_rows = report;
  torch::Tensor edit_noise;
  if (edit) {
    if (n != 1 || edit->latents.size(0) != tmax)
      throw Error(ErrorCode::kInternal, "edit", "an edit is one request at the input's length");
    // The input noised to the level of the first step run (SDEdit); with nothing skipped it is
    // the seed's noise alone, as a plain sample starts.
    edit_noise = z.clone();
    opt.skip_steps = edit->skip_steps;
    const int t0 = ddim_timesteps(sched.steps(), opt.steps)[static_cast<size_t>(edit->skip_steps)];
    if (edit->skip_steps > 0) z = sched.alpha(t0) * edit->latents.unsqueeze(0) + sched.sigma(t0) * edit_noise;
    bool keeps = false;
    for (bool k : edit->keep_groups) keeps = keeps || k;
    if (keeps)
      opt.constrain_z = [&](const torch::Tensor& zz, int t) {
        if (zz.size(0) == 0) return zz;
        auto held = t >= 0 ? sched.alpha(t) * edit->latents.unsqueeze(0) + sched.sigma(t) * edit_noise
                           : edit->latents.unsqueeze(0);
        auto out = zz.clone();
        for (int64_t k = 0; k < g; ++k)
          if (edit->keep_groups[static_cast<size_t>(k)]) out.select(2, k).copy_(held.select(2, k));
        return out;
      };
    // The start too: with nothing skipped it is the seed's noise, whose kept groups are the
    // noised input's as at every later step.
    if (keeps) z = opt.constrain_z(z, t0);
  }
  // The rows sampled to the end are those still active before the last report, which can still
  // drop a request (after its last step) so that it gets no result.
  const Grouping& grouping = regions();
  // The effort term steers each request toward its own absolute targets at its own length.
  std::vector<EffortTerm::Row> term_rows(rs.size());
  std::optional<EffortTerm> term;
  bool steers = false;
  for (const auto& r : rs)
    for (bool s : r.steered) steers = steers || s;
  if (rs[0].effort_term > 0 && steers) {
    const std::vector<float> typical(static_cast<size_t>(2 * g), 1.0f);
    for (size_t i = 0; i < rs.size(); ++i) {
      term_rows[i].target = norm_.absolute(rs[i].effort, rs[i].frames);
      term_rows[i].typical = norm_.absolute(typical, rs[i].frames);
      term_rows[i].steered = rs[i].steered;
      term_rows[i].steered.resize(static_cast<size_t>(2 * g), false);
      if (i < hold.size() && hold[i]) {
        // The metrics not named are steered too, toward the reference motion's own values (for
        // an edit: the input's, or with kept groups the reconstruction's, for the held ones).
        for (int64_t k = 0; k < g; ++k) {
          RegionEffort& t = term_rows[i].target.regions[static_cast<size_t>(k)];
          const RegionEffort& h = hold[i]->regions[static_cast<size_t>(k)];
          if (!term_rows[i].steered[static_cast<size_t>(2 * k)]) t.peak = h.peak;
          if (!term_rows[i].steered[static_cast<size_t>(2 * k + 1)]) t.collective = h.collective;
        }
        if (edit && !edit->held_metrics.empty())
          for (size_t m = 0; m < term_rows[i].steered.size() && m < edit->held_metrics.size(); ++m)
            term_rows[i].steered[m] = term_rows[i].steered[m] || edit->held_metrics[m];
        else
          term_rows[i].steered.assign(static_cast<size_t>(2 * g), true);
        // An edit has no reference sampled with a still region at 0: a region asked to be still is
        // left to the model, not held at the input's motion.
        if (edit)
          for (size_t m = 0; m < term_rows[i].steered.size() && m < rs[i].asked.size(); ++m)
            if (rs[i].asked[m] == Asked::kStill) term_rows[i].steered[m] = false;
      }
      term_rows[i].latent_frames = tps[i];
      if (edit) term_rows[i].frozen_groups = edit->keep_groups, term_rows[i].skate_ceiling = edit->skate_ceiling;
    }
    term.emplace(*vae_, mean_, std_, latent_scale_, grouping, rs[0].effort_term,
                 cfg_.at("sampling.effort_term_peak_softness").as<double>(), skeleton_.feet());
    // Each step of the term costs about a denoiser step at the small size (a decode and a VJP
    // through the decoder carrying one cotangent per steered metric), and the early steps' clean
    // latents are the blurriest guesses, which the model redraws anyway:
    // sampling.effort_term_from starts the term later.
    const double term_from = cfg_.at("sampling.effort_term_from").as<double>();
    opt.refine_x0 = [&, term_from](const torch::Tensor& x0, int step, int steps) {
      if (step <= static_cast<int>(std::floor(term_from * steps)) && step < steps) return x0;
      std::vector<const EffortTerm::Row*> rows;
      for (size_t i : active) rows.push_back(&term_rows[i]);
      // An edit's kept groups end as the input's latents: the term measures the motion with them.
      const torch::Tensor x = opt.constrain_z ? opt.constrain_z(x0, -1) : x0;
      return term->refine(x, rows, step == steps ? EffortTerm::kFinalIterations : 1);
    };
  }
  std::vector<size_t> sampled;
  opt.on_step = [&](int step, int steps) {
    if (step == steps) {
      sampled = active;
      report(step, steps);
    }
    return true;
  };
  auto z0 = ddim_sample(sched, vm, z, opt) / latent_scale_;
  std::vector<std::optional<SampleResult>> out(rs.size());
  for (size_t j = 0; j < sampled.size(); ++j) {
    const size_t i = sampled[j];
    if (std::find(active.begin(), active.end(), i) == active.end()) continue;  // dropped at the last step
    SampleResult r = decoded(z0.narrow(0, static_cast<int64_t>(j), 1).narrow(1, 0, tps[i]));
    r.requested = norm_.absolute(rs[i].effort, rs[i].frames);
    r.unknown_words = unknown_words(rs[i].prompt);
    r.asked = rs[i].asked;
    r.asked.resize(static_cast<size_t>(2 * g), Asked::kOverall);
    if (term && i < hold.size() && hold[i]) {
      // The metrics it did not name were steered toward the reference: that is what was asked.
      for (int64_t k = 0; k < g; ++k)
        for (int m = 0; m < 2; ++m) {
          const size_t at = static_cast<size_t>(2 * k + m);
          if (at < rs[i].steered.size() && rs[i].steered[at]) continue;
          if (edit && r.asked[at] == Asked::kStill) continue;                            // left to the model (above)
          if (edit && !edit->held_metrics.empty() && !edit->held_metrics[at]) continue;  // rides on a named region
          // A region asked to be still is held too, at the reference's value: the model's own
          // stillness (the reference is sampled with that region at 0).
          if (r.asked[at] != Asked::kStill) r.asked[at] = Asked::kHeld;
          RegionEffort& t = r.requested.regions[static_cast<size_t>(k)];
          (m == 0 ? t.peak : t.collective) = m == 0 ? hold[i]->regions[static_cast<size_t>(k)].peak
                                                    : hold[i]->regions[static_cast<size_t>(k)].collective;
        }
    }
    out[i] = std::move(r);
  }
  return out;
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

SampleRequest RunSampler::resolve_edit(const EffortRequest& q, const NdArray& features) const {
  EffortRequest e = q;
  e.frames = edit_frames(features, limits_, "edit");
  e.allow_extrapolation = true;  // checked below, on the scales of the input's own effort
  SampleRequest r = resolve_request(e, limits_, norm_);
  const NdArray cut = first_rows(features, r.frames);
  const std::vector<float> own = norm_.relative(compute_effort(hml::recover_from_ric(cut), regions()));
  // A scale is of the input's own effort; the global scale (what no region names) too.
  for (size_t m = 0; m < r.effort.size() && m < own.size(); ++m) {
    const Asked a = m < r.asked.size() ? r.asked[m] : Asked::kOverall;
    if (a == Asked::kScale || a == Asked::kOverall) r.effort[m] *= own[m];
    // A scale of nothing asks nothing: left to the model, as a target of 0 always is.
    if (a == Asked::kScale && r.effort[m] == 0) r.steered[m] = false, r.asked[m] = Asked::kStill;
  }
  if (!q.allow_extrapolation) check_extrapolation(r, limits_, norm_);
  return r;
}

SampleResult RunSampler::edit(const SampleRequest& r, const NdArray& features, const EditOptions& e,
                              const std::function<bool(int, int)>& on_step) {
  if (!(e.strength >= 0 && e.strength <= 1))
    throw Error(ErrorCode::kInvalidArgument, "strength", "must be in [0, 1], got " + std::to_string(e.strength));
  const int frames = edit_frames(features, limits_, "edit");
  if (r.frames != frames) throw Error(ErrorCode::kInternal, "edit", "the request was not resolved for this motion");
  const NdArray cut = first_rows(features, frames);
  const int skip = r.steps - static_cast<int>(std::lround(e.strength * r.steps));
  torch::Tensor latents;
  {
    torch::NoGradGuard ng;
    latents = vae_->encode(normalised(cut, "edit")).mean;  // [1, T', G, C], unscaled
  }
  if (skip >= r.steps) {
    // Nothing to denoise: the motion as the VAE gives it back.
    torch::NoGradGuard ng;
    SampleResult out = decoded(latents);
    out.requested = out.measured;
    out.asked.assign(r.effort.size(), Asked::kHeld);
    out.unknown_words = unknown_words(r.prompt);
    return out;
  }
  EditStart start;
  start.latents = (latents[0] * latent_scale_).contiguous();
  start.skip_steps = skip;
  const size_t groups = regions().groups.size();
  start.keep_groups.assign(groups, false);
  if (e.keep_unnamed) {
    for (size_t k = 0; k < groups; ++k)
      start.keep_groups[k] = !(r.steered[2 * k] || r.steered[2 * k + 1]) && r.asked[2 * k] != Asked::kStill &&
                             r.asked[2 * k + 1] != Asked::kStill;
    // The root travels as far as the legs step: an edit of the root's region (faster, slower or
    // still) frees the regions that carry it over the ground, whose feet would otherwise slide
    // with it; under the effort term the skating bound below keeps the planted ones planted.
    // The root is joint 0 (a skeleton file with another is refused).
    bool root_freed = false;
    for (size_t k = 0; k < groups; ++k) {
      const auto& members = regions().groups[k];
      root_freed =
          root_freed || (!start.keep_groups[k] && std::find(members.begin(), members.end(), 0) != members.end());
    }
    const std::vector<bool> carriers = skeleton_.ground_carriers();
    if (root_freed)
      for (size_t c = 0; c < groups; ++c) start.keep_groups[c] = start.keep_groups[c] && !carriers[c];
  }
  // Under the effort term the metrics not named are held at the input's own values (the input
  // is this request's reference motion). With their groups kept they stay the input's but for
  // what the decoder mixes in from the freed groups: the term could reach a spine's target by
  // moving the root through the spine's group. So the regions that do not ride on a named one
  // are held at what the kept groups give, the reconstruction's effort; those that ride on it
  // (everything on the root, arms and head on the spine) are left to move with their carrier.
  std::vector<std::optional<EffortTable>> hold(1);
  bool named = false, unnamed = false;
  for (bool st : r.steered) (st ? named : unnamed) = true;
  // The reconstruction: what the kept groups give, and the feet's contact an edit must not lose.
  std::optional<SampleResult> reconstruction;
  if (r.effort_term > 0 && named) {
    torch::NoGradGuard ng;
    reconstruction = decoded(latents);
    // A reconstruction that does not skate at all still bounds (0 would be no bound), ten times
    // above the 1e-6 m/frame the differentiable speed's smoothing adds. A skeleton without feet
    // has nothing to bound.
    const double ratio = cfg_.at("sampling.edit_skate_ceiling").as<double>();
    if (ratio > 0 && !skeleton_.feet().empty())
      start.skate_ceiling = std::max(1e-5, ratio * foot_skate(reconstruction->joints, skeleton_));
  }
  if (r.effort_term > 0 && named && unnamed && !e.keep_unnamed) {
    hold[0] = norm_.absolute(r.effort, frames);  // the input's own effort, times the global scale
  } else if (r.effort_term > 0 && named && unnamed) {
    hold[0] = reconstruction->measured;
    // Every group the edit frees carries what rides on it: a named region, and one asked still.
    std::vector<bool> carried(groups, false);
    for (size_t k = 0; k < groups; ++k)
      if (!start.keep_groups[k]) {
        carried[k] = true;
        const std::vector<bool> riders = regions().riding_on(static_cast<int>(k), skeleton_.parents);
        for (size_t o = 0; o < groups; ++o) carried[o] = carried[o] || riders[o];
      }
    start.held_metrics.assign(2 * groups, false);
    for (size_t k = 0; k < groups; ++k) start.held_metrics[2 * k] = start.held_metrics[2 * k + 1] = !carried[k];
  }
  auto out = sample_pass(
      {r},
      [&](int step, int steps, const std::vector<size_t>& active) {
        return std::vector<bool>(active.size(), !on_step || on_step(step, steps));
      },
      hold, &start);
  if (!out[0]) throw Error(ErrorCode::kCancelled, "edit", "stopped before the last DDIM step");
  SampleResult res = std::move(*out[0]);
  for (size_t k = 0; k < groups; ++k)
    if (start.keep_groups[k]) res.asked[2 * k] = res.asked[2 * k + 1] = Asked::kHeld;
  return res;
}

}  // namespace effort
