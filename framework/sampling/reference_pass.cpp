// The reference pass: under the effort term, a request that names some metrics holds the others at
// what its motion has without the named targets (steering.h's reference_request), sampled first,
// once for the requests that share it, and never where this sampler has sampled that plain motion
// before (references_ remembers its effort).
#include <algorithm>
#include <cstdint>

#include "framework/core/error.h"
#include "framework/core/phase_timer.h"
#include "framework/sampling/run_sampler.h"

namespace effort {
namespace {

// The distinct plain requests of a batch, which one each request holds at (SIZE_MAX: none) and
// the requests that hold at each.
struct ReferencePlan {
  std::vector<SampleRequest> references;
  std::vector<size_t> of;
  std::vector<std::vector<size_t>> users;
};

ReferencePlan plan_references(const std::vector<SampleRequest>& rs) {
  ReferencePlan p;
  p.of.assign(rs.size(), SIZE_MAX);
  for (size_t i = 0; i < rs.size(); ++i) {
    const std::optional<SampleRequest> q = reference_request(rs[i]);
    if (!q) continue;
    // The same plain motion: the model sees the same caption, noise, length and effort values.
    for (size_t j = 0; j < p.references.size() && p.of[i] == SIZE_MAX; ++j) {
      const SampleRequest& o = p.references[j];
      if (o.prompt == q->prompt && o.seed == q->seed && o.frames == q->frames &&
          o.effort.values() == q->effort.values())
        p.of[i] = j;
    }
    if (p.of[i] == SIZE_MAX) {
      p.of[i] = p.references.size();
      p.references.push_back(*q);
    }
  }
  p.users.resize(p.references.size());
  for (size_t i = 0; i < rs.size(); ++i)
    if (p.of[i] != SIZE_MAX) p.users[p.of[i]].push_back(i);
  return p;
}

}  // namespace

std::vector<std::optional<SampleResult>> RunSampler::generate_batch(const std::vector<SampleRequest>& rs,
                                                                    const BatchProgress& progress) {
  const ReferencePlan plan = plan_references(rs);
  const std::vector<SampleRequest>& references = plan.references;
  const std::vector<size_t>& reference_of = plan.of;
  // Plain motions sampled here become references for later requests.
  auto remember_plain = [&](const std::vector<SampleRequest>& asked,
                            const std::vector<std::optional<SampleResult>>& got) {
    for (size_t i = 0; i < asked.size(); ++i)
      if (got[i] && is_plain(asked[i])) references_.put(asked[i], got[i]->measured);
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
  const std::vector<std::vector<size_t>>& users = plan.users;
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

}  // namespace effort
