#include "framework/sampling/steering.h"

namespace effort {

bool term_runs(const std::vector<SampleRequest>& batch) {
  if (batch.empty() || batch[0].effort_term <= 0) return false;
  for (const auto& r : batch)
    if (r.effort.names_any()) return true;
  return false;
}

SteeringPlan plan_steering(const SampleRequest& r, const std::optional<EffortTable>& hold, const EditSteering* edit,
                           bool term, const EffortNormaliser& norm, int64_t latent_frames) {
  const size_t groups = r.effort.size();
  SteeringPlan p;
  p.requested = norm.absolute(r.effort, r.frames);
  p.held.assign(groups, {false, false});
  p.asked.resize(groups);
  for (size_t k = 0; k < groups; ++k)
    for (int m = 0; m < PerMetric<bool>::kCount; ++m) p.asked[k][m] = r.effort.regions[k][m].asked;
  if (term) {
    p.row.target = p.requested;
    p.row.typical = norm.absolute(EffortAsk::overall(groups, 1), r.frames);
    p.row.steered.resize(groups);
    p.row.latent_frames = latent_frames;
    if (edit) p.row.frozen_groups = edit->keep_groups, p.row.skate_ceiling = edit->skate_ceiling;
  }
  for (size_t k = 0; k < groups && term && hold; ++k)
    for (int m = 0; m < PerMetric<bool>::kCount; ++m) {
      const MetricAsk& a = r.effort.regions[k][m];
      if (a.named()) continue;
      // An edit has no reference sampled with a still region at 0: a region asked to be still is
      // left to the model, not held at the input's motion.
      if (edit && a.asked == Asked::kStill) continue;
      // With kept groups, only the regions not riding on a freed one are held.
      if (edit && !edit->held.empty() && !edit->held[k][m]) continue;
      p.held[k][m] = true;
      // A region asked to be still is held too, at the reference's value: the model's own
      // stillness (a generated request's reference is sampled with that region at 0).
      if (a.asked != Asked::kStill) p.asked[k][m] = Asked::kHeld;
      const RegionEffort& h = hold->regions[k];
      (m == 0 ? p.requested.regions[k].peak : p.requested.regions[k].collective) = m == 0 ? h.peak : h.collective;
    }
  if (term) {
    for (size_t k = 0; k < groups; ++k)
      for (int m = 0; m < PerMetric<bool>::kCount; ++m) {
        p.row.steered[k][m] = r.effort.regions[k][m].named() || p.held[k][m];
        // The held metrics are steered toward the reference's own values.
        if (p.held[k][m])
          (m == 0 ? p.row.target.regions[k].peak : p.row.target.regions[k].collective) =
              m == 0 ? hold->regions[k].peak : hold->regions[k].collective;
      }
  }
  // An edit's kept groups are the input's: every metric of their regions is held there.
  if (edit)
    for (size_t k = 0; k < groups && k < edit->keep_groups.size(); ++k)
      if (edit->keep_groups[k]) p.asked[k] = {Asked::kHeld, Asked::kHeld};
  return p;
}

std::optional<SampleRequest> reference_request(const SampleRequest& r) {
  if (r.effort_term <= 0 || !r.effort.names_any() || r.effort.names_all()) return std::nullopt;
  SampleRequest q = r;
  q.effort_term = 0;
  q.effort = r.effort.plain();
  return q;
}

}  // namespace effort
