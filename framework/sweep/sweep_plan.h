#pragma once
// What the sweep's launchers share (framework/sweep/sweep_runner.h): the record of earlier
// invocations, the plan of what to train and evaluate, and how a job's end is written into a
// point's outcome. Internal to framework/sweep/.
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "framework/core/file_io.h"
#include "framework/core/json_fwd.h"
#include "framework/sweep/sweep_runner.h"

namespace effort {

/// A job of the sweep: training a point, or one protocol on a finished point.
struct Task {
  size_t point;
  std::string protocol;  // empty: training
};

/// Fills stage, steps and best_val from the point's logs.
void read_progress(const std::string& dir, PointOutcome& p);
/// The last `n` non-empty lines of a log (progress redraws read as lines), joined by " | ".
std::string log_tail(const std::string& path, int n = 1);
std::string now_text();
/// Every point stays in the record; --only picks the ones this invocation works on.
std::vector<bool> select_points(const std::vector<SweepRun>& runs, const std::vector<std::string>& only);
/// What earlier invocations recorded in DIR/sweep.json (their training time, job ids, and the
/// points left out now).
std::map<std::string, PointOutcome> read_record(const std::string& record);
/// Writes DIR/sweep.json atomically (the old record or the new one, never a torn one).
void write_record(const std::string& record, const Json& doc);
/// The lock a sweep holds on its folder (DIR/sweep.lock) while it runs: a second sweep on the
/// same folder is refused instead of the two overwriting each other's record and points.
FileLock lock_sweep_folder(const std::string& run_dir);

/// The points' records and the first jobs: each selected point's folder and point.yaml (refused
/// where the sweep file changed since it was trained), its training or, when it has finished, its
/// evaluations; evaluations of finished points first, then training in the sweep's order.
struct SweepPlan {
  const SweepOptions& o;
  SweepSummary summary;
  std::deque<Task> queue;
  std::string point_dir(size_t i) const { return o.run_dir + "/" + summary.points[i].name; }
  /// Queues the protocols not yet run on finished point i.
  void queue_evals(size_t i);
};
SweepPlan plan_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs,
                     const std::vector<bool>& selected, const std::map<std::string, PointOutcome>& earlier,
                     const SweepOptions& o);

/// Writes how a training job ended into `p` (finished, interrupted or failed with its log's last
/// lines); `wall` seconds are added to its time. Returns whether the point finished.
bool end_training(PointOutcome& p, const std::string& dir, int wait_status, const std::string& log, bool stopped,
                  double wall);
/// The same for an evaluation job of `protocol`.
void end_eval(PointOutcome& p, const std::string& dir, const std::string& protocol, int wait_status,
              const std::string& log, bool stopped, double wall);

}  // namespace effort
