#pragma once
// How a request is steered, decided in one place: which metrics the effort term steers, toward
// what, which are held at a reference motion's effort, and what each metric is reported as
// asked for. A resolved request is never rewritten; what sampling adds to it is in the plan.
#include <cstdint>
#include <optional>
#include <vector>

#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_normaliser.h"
#include "framework/motion/effort_request.h"
#include "framework/sampling/effort_term.h"

namespace effort {

/// What an edit adds to its request's steering (decided by plan_edit, framework/sampling/run_edit.h).
struct EditSteering {
  /// [G] latent groups held at the input's (latent group g is effort region g); empty: none.
  std::vector<bool> keep_groups;
  /// With kept groups, the metrics held at the reference besides the named ones; empty: every
  /// metric not named, as for a generated request's reference.
  MetricMask held;
  /// The effort term's skating bound (EffortTerm::Row::skate_ceiling); 0: none.
  double skate_ceiling = 0;
};

/// One request's steering in one batched pass.
struct SteeringPlan {
  /// What the effort term steers toward (used only when the term runs on the pass).
  EffortTerm::Row row;
  /// The metrics held at the reference's effort (a subset of row.steered).
  MetricMask held;
  /// What each metric was asked for: absolute, a held one at the reference's value.
  EffortTable requested;
  AskedTable asked;
};

/// Whether the effort term runs on a pass of these requests: its weight is set (they share it)
/// and one of them names a metric.
bool term_runs(const std::vector<SampleRequest>& batch);

/// The plan for `r` in a pass where the term runs (`term`) or not. `hold`, where set, is the
/// reference motion's effort its metrics not named are held at (a generated request's plain
/// motion, an edit's input, or its reconstruction); `edit`, for an edit, what the edit adds.
SteeringPlan plan_steering(const SampleRequest& r, const std::optional<EffortTable>& hold, const EditSteering* edit,
                           bool term, const EffortNormaliser& norm, int64_t latent_frames);

/// The plain request whose motion a generated request's unnamed metrics are held at, where it has
/// one: under the effort term, a request that names some metrics but not all. The same seed, noise,
/// length and overall scale, nothing named and no term: so one region's request leaves the other
/// regions as they were, rather than as the model's habit of moving the body together makes them.
std::optional<SampleRequest> reference_request(const SampleRequest& r);

/// Whether a request's motion is decided by the fields the reference cache keys on alone: it names
/// nothing, so the effort term (whatever its weight) never acts on it.
inline bool is_plain(const SampleRequest& r) { return !r.effort.names_any(); }

}  // namespace effort
