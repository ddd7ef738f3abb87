#include "framework/sweep/sweep_plan.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <sstream>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

/// The last logged step and the best validation loss of one stage's metrics.jsonl.
struct StageLog {
  long step = -1;
  double best_val = -1;
};

StageLog read_stage_log(const std::string& path) {
  StageLog s;
  std::error_code ec;
  if (!fs::exists(path, ec)) return s;
  std::istringstream in(read_file(path));
  std::string line;
  while (std::getline(in, line)) {
    // A training killed mid-write leaves a partial last line: it says nothing yet, so skip it.
    const Json j = Json::parse(line, nullptr, false);
    if (!j.is_object()) continue;
    const double step = json_double(j, "step"), val = json_double(j, "val_loss");
    if (std::isfinite(step)) s.step = static_cast<long>(step);
    if (std::isfinite(val) && (s.best_val < 0 || val < s.best_val)) s.best_val = val;
  }
  return s;
}

/// The denoiser's best validation loss that `effort train` wrote on finishing, or `fallback`.
double finished_best_val(const std::string& dir, double fallback) {
  try {
    const double v = json_double(read_json_file(dir + "/finished.json"), "best_val");
    return std::isfinite(v) ? v : fallback;
  } catch (const Error&) {
    return fallback;
  }
}

}  // namespace

void read_progress(const std::string& dir, PointOutcome& p) {
  StageLog vae = read_stage_log(dir + "/vae/metrics.jsonl"), den = read_stage_log(dir + "/denoiser/metrics.jsonl"),
           student = read_stage_log(dir + "/student/distill/metrics.jsonl");
  if (student.step >= 0) {
    // The distill stage (distill.after_training); the point's validation loss stays the denoiser's.
    p.stage = "distill";
    p.steps = student.step;
    p.best_val = den.best_val;
  } else if (den.step >= 0) {
    p.stage = "denoiser";
    p.steps = den.step;
    p.best_val = den.best_val;
  } else if (vae.step >= 0) {
    p.stage = "vae";
    p.steps = vae.step;
  }
}

std::string log_tail(const std::string& path, int n) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return "";
  std::string text = read_file(path);
  // Progress redraws use \r: the last complete statements are what matter.
  for (char& c : text)
    if (c == '\r') c = '\n';
  std::istringstream in(text);
  std::deque<std::string> last;
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t") != std::string::npos && line.rfind("===", 0) != 0) {
      last.push_back(trim(line));
      if (static_cast<int>(last.size()) > n) last.pop_front();
    }
  return join(std::vector<std::string>(last.begin(), last.end()), " | ");
}

std::string now_text() {
  std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

/// Every point stays in the record; --only picks the ones this invocation works on.
std::vector<bool> select_points(const std::vector<SweepRun>& runs, const std::vector<std::string>& only) {
  std::vector<bool> selected(runs.size(), only.empty());
  std::vector<std::string> names;
  for (const auto& r : runs) names.push_back(r.name);
  for (const auto& n : only) {
    auto it = std::find(names.begin(), names.end(), n);
    if (it == names.end())
      throw Error(
          ErrorCode::kInvalidArgument, "--only",
          "'" + n + "' is not a point of this sweep" + did_you_mean(n, names) + " (points: " + join(names, ", ") + ")");
    selected[static_cast<size_t>(it - names.begin())] = true;
  }
  return selected;
}

/// What earlier invocations recorded in DIR/sweep.json: their training time, and the points left out now.
void write_record(const std::string& record, const Json& doc) {
  write_file_atomic(record, dump_json(doc) + "\n", "sweep.record_write");
}

FileLock lock_sweep_folder(const std::string& run_dir) {
  return FileLock(run_dir + "/sweep.lock", "the sweep folder " + run_dir);
}

std::map<std::string, PointOutcome> read_record(const std::string& record) {
  std::map<std::string, PointOutcome> earlier;
  std::error_code ec;
  if (!fs::exists(record, ec)) return earlier;
  try {
    const Json j = read_json_file(record);
    if (!j.is_object() || !j.contains("points") || !j["points"].is_array())
      throw Error(ErrorCode::kInvalidArgument, record, "has no points list");
    for (const auto& p : j["points"]) {
      PointOutcome e;
      e.name = json_text(p, "name");
      if (e.name.empty()) {
        log::warn(record, ": a point without a name is ignored");
        continue;
      }
      e.overrides = json_text(p, "overrides");
      e.status = json_text(p, "status", "not run");
      e.stage = json_text(p, "stage");
      const double steps = json_double(p, "steps"), best = json_double(p, "best_val"), wall = json_double(p, "wall_s");
      e.steps = std::isfinite(steps) ? static_cast<long>(steps) : 0;
      e.best_val = std::isfinite(best) ? best : -1;
      e.wall_s = std::isfinite(wall) ? wall : 0;
      e.error = json_text(p, "error");
      e.job = json_text(p, "job");
      if (p.contains("eval_jobs") && p["eval_jobs"].is_object())
        for (const auto& [proto, id] : p["eval_jobs"].items())
          if (id.is_string()) e.eval_jobs[proto] = id.get<std::string>();
      if (p.contains("evals") && p["evals"].is_object())
        for (const auto& [proto, state] : p["evals"].items())
          if (state.is_string()) e.evals[proto] = state.get<std::string>();
      earlier[e.name] = e;
    }
  } catch (const std::exception& e) {
    log::warn(record, ": unreadable (", e.what(), "); earlier wall times are not carried over");
  }
  return earlier;
}

void SweepPlan::queue_evals(size_t i) {
  std::error_code ec;
  for (const auto& proto : o.evals) {
    if (fs::exists(eval_output(point_dir(i), proto), ec)) {
      summary.points[i].evals[proto] = "done";
    } else {
      summary.points[i].evals[proto] = "not run";
      queue.push_back({i, proto});
    }
  }
}

SweepPlan plan_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs,
                     const std::vector<bool>& selected, const std::map<std::string, PointOutcome>& earlier,
                     const SweepOptions& o) {
  SweepPlan plan{o, {}, {}};
  SweepSummary& summary = plan.summary;
  std::deque<Task>& queue = plan.queue;
  std::error_code ec;
  auto point_dir = [&](size_t i) { return plan.point_dir(i); };
  auto queue_evals = [&](size_t i) { plan.queue_evals(i); };
  for (size_t i = 0; i < runs.size(); ++i) {
    PointOutcome p;
    p.name = runs[i].name;
    p.overrides = runs[i].overrides_text();
    auto e = earlier.find(p.name);
    if (!selected[i] && e != earlier.end()) p = e->second;  // left as it was
    if (e != earlier.end()) p.evals = e->second.evals;      // protocols not asked for now stay recorded
    p.selected = selected[i];
    if (e != earlier.end()) p.wall_s = e->second.wall_s, p.job = e->second.job, p.eval_jobs = e->second.eval_jobs;
    summary.points.push_back(p);
  }
  for (size_t i = 0; i < runs.size(); ++i) {
    if (!selected[i]) continue;
    PointOutcome& p = summary.points[i];
    const std::string dir = point_dir(i);
    fs::create_directories(dir, ec);
    if (ec) {
      p.status = "failed";
      p.error = dir + ": cannot create the point's folder: " + ec.message();
      continue;
    }
    const std::string point_file = dir + "/point.yaml";
    std::string text = "# point " + p.name + " of sweep " + sweep_name +
                       (p.overrides.empty() ? "" : ": " + p.overrides) + "\n" + runs[i].config.dump(false);
    if (fs::exists(point_file, ec) && read_file(point_file) != text) {
      p.status = "failed";
      p.error = point_file +
                " holds a different config (the sweep file changed since this point was trained); "
                "remove " +
                dir + " to train it again, or give another --run-dir";
      continue;
    }
    write_file_atomic(point_file, text);
    read_progress(dir, p);
    if (fs::exists(dir + "/finished.json", ec)) {
      p.status = "already finished";
      p.best_val = finished_best_val(dir, p.best_val);
      queue_evals(i);
    } else {
      queue.push_front({i, ""});
    }
  }
  // Evaluations of points already finished first (they are short and give results early),
  // then training in the sweep's order.
  std::stable_sort(queue.begin(), queue.end(), [](const Task& a, const Task& b) {
    if (a.protocol.empty() != b.protocol.empty()) return !a.protocol.empty();
    return a.point < b.point;
  });

  return plan;
}

bool end_training(PointOutcome& p, const std::string& dir, int status, const std::string& log, bool stopped,
                  double wall) {
  std::error_code ec;
  const std::string why = describe_exit(status);
  p.wall_s += wall;
  read_progress(dir, p);
  if (status == 0 && fs::exists(dir + "/finished.json", ec)) {
    p.status = "finished";
    p.error.clear();
    p.best_val = finished_best_val(dir, p.best_val);
    log::info("sweep: ", p.name, " finished", wall > 0 ? " in " + format_duration(wall) : "", ", best val ",
              fixed(p.best_val, 4));
    return true;
  }
  if (stopped) {
    p.status = "interrupted";
    log::warn("sweep: ", p.name, " interrupted at ", p.stage, " step ", p.steps,
              "; the next `effort sweep` resumes it");
    return false;
  }
  const std::string tail = log_tail(log, 3);
  p.status = "failed";
  p.error = "training " + why + (status == 0 ? " without finishing" : "") + (tail.empty() ? "" : ": " + tail) +
            " (log " + log + ")";
  log::error("sweep: ", p.name, " failed: ", p.error);
  return false;
}

void end_eval(PointOutcome& p, const std::string& dir, const std::string& protocol, int status, const std::string& log,
              bool stopped, double wall) {
  std::error_code ec;
  if (status == 0 && fs::exists(eval_output(dir, protocol), ec)) {
    p.evals[protocol] = "done";
    log::info("sweep: ", p.name, " ", protocol, " done", wall > 0 ? " in " + format_duration(wall) : "");
    return;
  }
  const std::string tail = log_tail(log, 3);
  p.evals[protocol] =
      stopped ? "interrupted"
              : "failed: " + describe_exit(status) + (tail.empty() ? "" : ": " + tail) + " (log " + log + ")";
  if (!stopped) log::error("sweep: ", p.name, " ", protocol, " ", p.evals[protocol]);
}

}  // namespace effort
