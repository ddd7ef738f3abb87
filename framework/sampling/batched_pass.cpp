// One batched DDIM pass over requests that share steps and guidance weights: each request's noise
// from its own seed, the conditions of every guidance branch, and the DDIM hooks that add progress,
// the effort term and an edit's held latent groups.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>

#include "framework/core/error.h"
#include "framework/core/phase_timer.h"
#include "framework/core/seeding.h"
#include "framework/sampling/effort_term.h"
#include "framework/sampling/run_sampler.h"

namespace effort {
namespace {

// What DDIM's steps get from this pass. `active` (indices into the batch) are the requests still
// sampled, in the order of DDIM's rows.
class PassHooks : public DdimHooks {
 public:
  PassHooks(std::vector<size_t>& active, const RunSampler::BatchProgress& progress)
      : active_(active), progress_(progress) {}

  // An edit: the latent groups `keep` stay at the input's latents noised to each step's level
  // (`noise` is the seed's), and at the input's own at the end.
  void hold_groups(const NoiseSchedule& sched, torch::Tensor latents, torch::Tensor noise, std::vector<bool> keep) {
    sched_ = &sched, latents_ = std::move(latents), noise_ = std::move(noise), keep_ = std::move(keep);
  }
  bool holds_groups() const { return std::find(keep_.begin(), keep_.end(), true) != keep_.end(); }

  // The effort term on each active request's row, from the step after `from` of the steps.
  void steer(const EffortTerm& term, std::vector<const EffortTerm::Row*> rows, double from) {
    term_ = &term, rows_ = std::move(rows), term_from_ = from;
  }

  torch::Tensor constrain(const torch::Tensor& z, int t) override {
    if (!holds_groups() || z.size(0) == 0) return z;
    auto held = t >= 0 ? sched_->alpha(t) * latents_.unsqueeze(0) + sched_->sigma(t) * noise_ : latents_.unsqueeze(0);
    auto out = z.clone();
    for (size_t k = 0; k < keep_.size(); ++k)
      if (keep_[k]) out.select(2, static_cast<int64_t>(k)).copy_(held.select(2, static_cast<int64_t>(k)));
    return out;
  }

  // Each step of the term costs about a denoiser step at the small size (a decode and a VJP
  // through the decoder carrying one cotangent per steered metric), and the early steps' clean
  // latents are the blurriest guesses, which the model redraws anyway: sampling.effort_term_from
  // starts the term later.
  torch::Tensor refine_x0(const torch::Tensor& x0, int step, int steps) override {
    if (!term_) return x0;
    if (step <= static_cast<int>(std::floor(term_from_ * steps)) && step < steps) return x0;
    std::vector<const EffortTerm::Row*> rows;
    for (size_t i : active_) rows.push_back(rows_[i]);
    // An edit's kept groups end as the input's latents: the term measures the motion with them.
    const torch::Tensor x = holds_groups() ? constrain(x0, -1) : x0;
    return term_->refine(x, rows, step == steps ? EffortTerm::kFinalIterations : 1);
  }

  // A consistency sampler's fresh noise after each step: each request's own, from its seed and the
  // step, at its own length (zeros past it), so that batching does not change it.
  void seed_noise(std::vector<uint64_t> seeds, std::vector<int64_t> lengths) {
    seeds_ = std::move(seeds), lengths_ = std::move(lengths);
  }
  torch::Tensor fresh_noise(int step, const torch::Tensor& like) override {
    auto out = torch::zeros_like(like);
    for (size_t j = 0; j < active_.size(); ++j) {
      const size_t i = active_[j];
      auto gen = at::detail::createCPUGenerator(mix_seed(seeds_[i], static_cast<uint64_t>(step)));
      const int64_t t = lengths_[i];
      out[static_cast<int64_t>(j)].narrow(0, 0, t).copy_(
          torch::randn({1, t, like.size(2), like.size(3)}, gen, torch::kFloat32)[0]);
    }
    return out;
  }

  std::vector<bool> keep(int step, int steps, int64_t rows) override {
    if (rows != static_cast<int64_t>(active_.size()))
      throw Error(ErrorCode::kInternal, "sample", "DDIM's rows are not the requests still sampled");
    std::vector<bool> keep = progress_ ? progress_(step, steps, active_) : std::vector<bool>(active_.size(), true);
    if (keep.size() != active_.size())
      throw Error(ErrorCode::kInternal, "sample", "batch progress returned the wrong size");
    std::vector<size_t> still;
    for (size_t j = 0; j < active_.size(); ++j)
      if (keep[j]) still.push_back(active_[j]);
    active_ = still;
    return keep;
  }

 private:
  std::vector<size_t>& active_;
  const RunSampler::BatchProgress& progress_;
  const NoiseSchedule* sched_ = nullptr;
  torch::Tensor latents_, noise_;
  std::vector<bool> keep_;
  const EffortTerm* term_ = nullptr;
  std::vector<const EffortTerm::Row*> rows_;
  double term_from_ = 0;
  std::vector<uint64_t> seeds_;
  std::vector<int64_t> lengths_;
};

}  // namespace

VelocityModel RunSampler::conditioned_model(const std::vector<SampleRequest>& rs, const torch::Tensor& pad,
                                            const std::vector<size_t>& active) {
  const int64_t g = vae_->latent_groups();
  std::vector<torch::Tensor> efforts;
  std::vector<std::string> captions, reference_captions;
  for (const SampleRequest& r : rs) {
    efforts.push_back(torch::tensor(r.effort.values()).view({1, g, 2}));
    // The speed the adverb baseline phrases is the mean relative peak, as in training.
    captions.push_back(model_->conditioning().caption(r.prompt, r.effort.mean_peak()));
    // The effort guidance's reference: the same request at typical effort (for the adverb
    // baseline, the caption without an adverb).
    reference_captions.push_back(model_->conditioning().caption(r.prompt, 1.0));
  }
  // The conditions are the same at every step: each pattern of branches is built once per set
  // of requests still sampled.
  struct Rows {
    TextStates text;
    torch::Tensor effort, pad;
  };
  auto built = std::make_shared<std::map<std::pair<std::vector<Branch>, std::vector<size_t>>, Rows>>();
  const torch::Tensor reference = torch::ones({1, g, 2});
  // A distilled student takes the guidance weight as an input (one per batch: same_batch).
  const double guidance = rs[0].guidance;
  const bool student = distill_.student();
  return [this, built, efforts, captions, reference_captions, reference, pad, &active, guidance, student](
             const torch::Tensor& zz, const torch::Tensor& t, const std::vector<Branch>& rows) {
    auto key = std::make_pair(rows, active);
    auto it = built->find(key);
    if (it == built->end()) {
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
               ->emplace(key, Rows{model_->text().encode(caps), torch::cat(eff),
                                   pad.index_select(0, torch::tensor(which, torch::kLong))})
               .first;
    }
    phases::Scope phase("denoiser forward (all guidance branches)");
    return model_->forward_encoded(zz, t, it->second.text, it->second.effort, it->second.pad,
                                   student ? torch::full({zz.size(0)}, guidance) : torch::Tensor());
  };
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
    if (r.effort.size() != static_cast<size_t>(g) || r.frames % ds != 0 || r.frames < ds)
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
  for (int64_t i = 0; i < n; ++i) {
    auto gen = at::detail::createCPUGenerator(rs[static_cast<size_t>(i)].seed);
    z[i].narrow(0, 0, tps[i]).copy_(torch::randn({1, tps[i], g, c}, gen, torch::kFloat32)[0]);
    pad[i].narrow(0, tps[i], tmax - tps[i]).fill_(true);
  }
  std::vector<size_t> active(rs.size());
  for (size_t i = 0; i < active.size(); ++i) active[i] = i;
  const VelocityModel vm = conditioned_model(rs, pad, active);
  const NoiseSchedule sched = diffusion_.noise_schedule();
  DdimOptions opt;
  opt.steps = rs[0].steps;
  opt.guidance = rs[0].guidance;
  opt.effort_guidance = rs[0].effort_guidance;
  opt.consistency = distill_.student();
  opt.consistency_skip = distill_.skip;
  opt.consistency_noise = settings_.consistency_noise;
  PassHooks hooks(active, progress);
  if (opt.consistency) {
    std::vector<uint64_t> seeds;
    for (const SampleRequest& r : rs) seeds.push_back(r.seed);
    hooks.seed_noise(seeds, tps);
  }
  if (edit) {
    if (n != 1 || edit->latents.size(0) != tmax)
      throw Error(ErrorCode::kInternal, "edit", "an edit is one request at the input's length");
    // The input noised to the level of the first step run (SDEdit); with nothing skipped it is
    // the seed's noise alone, as a plain sample starts.
    const torch::Tensor noise = z.clone();
    opt.skip_steps = edit->skip_steps;
    const int t0 = sampler_timesteps(sched.steps(), opt)[static_cast<size_t>(edit->skip_steps)];
    if (edit->skip_steps > 0) z = sched.alpha(t0) * edit->latents.unsqueeze(0) + sched.sigma(t0) * noise;
    hooks.hold_groups(sched, edit->latents, noise, edit->steering.keep_groups);
    // The start too: with nothing skipped it is the seed's noise, whose kept groups are the
    // noised input's as at every later step.
    z = hooks.constrain(z, t0);
  }
  // Each request's steering, decided once; the effort term steers each toward its own absolute
  // targets at its own length.
  const bool term_on = term_runs(rs);
  std::vector<SteeringPlan> plans;
  for (size_t i = 0; i < rs.size(); ++i)
    plans.push_back(plan_steering(rs[i], i < hold.size() ? hold[i] : std::nullopt, edit ? &edit->steering : nullptr,
                                  term_on, norm_, tps[i]));
  std::optional<EffortTerm> term;
  if (term_on) {
    term.emplace(*vae_, mean_, std_, latent_scale_, regions(), rs[0].effort_term, settings_.effort_term_peak_softness,
                 skeleton_.feet());
    std::vector<const EffortTerm::Row*> rows;
    for (const SteeringPlan& p : plans) rows.push_back(&p.row);
    hooks.steer(*term, rows, settings_.effort_term_from);
  }
  // The rows sampled to the end are those still active after the last report, which can still
  // drop a request (after its last step) so that it gets no result.
  auto z0 = ddim_sample(sched, vm, z, opt, &hooks) / latent_scale_;
  std::vector<std::optional<SampleResult>> out(rs.size());
  for (size_t j = 0; j < active.size(); ++j) {
    const size_t i = active[j];
    SampleResult r = decoded(z0.narrow(0, static_cast<int64_t>(j), 1).narrow(1, 0, tps[i]));
    r.requested = plans[i].requested;
    r.asked = plans[i].asked;
    r.unknown_words = unknown_words(rs[i].prompt);
    out[i] = std::move(r);
  }
  return out;
}

}  // namespace effort
