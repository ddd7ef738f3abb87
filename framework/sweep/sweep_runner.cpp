#include "framework/sweep/sweep_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <set>
#include <sstream>
#include <thread>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"
#include "framework/motion/npy.h"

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

/// Fills stage, steps and best_val from the point's logs.
void read_progress(const std::string& dir, PointOutcome& p) {
  StageLog vae = read_stage_log(dir + "/vae/metrics.jsonl"), den = read_stage_log(dir + "/denoiser/metrics.jsonl");
  if (den.step >= 0) {
    p.stage = "denoiser";
    p.steps = den.step;
    p.best_val = den.best_val;
  } else if (vae.step >= 0) {
    p.stage = "vae";
    p.steps = vae.step;
  }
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

std::string last_line(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return "";
  std::string text = read_file(path);
  // Progress redraws use \r: the last complete statement is what matters.
  for (char& c : text)
    if (c == '\r') c = '\n';
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t") != std::string::npos && line.rfind("===", 0) != 0) last = line;
  return trim(last);
}

std::string now_text() {
  std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

/// A job of the sweep: training a point, or one protocol on a finished point.
struct Task {
  size_t point;
  std::string protocol;  // empty: training
};

struct Running {
  Task task;
  pid_t pid;
  std::chrono::steady_clock::time_point start;
  std::string log;
};

int open_log(const std::string& path, const std::string& header) {
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(ErrorCode::kIo, path, std::string("cannot open the log: ") + std::strerror(errno));
  std::string h = "=== " + header + " (" + now_text() + ") ===\n";
  (void)!::write(fd, h.data(), h.size());
  return fd;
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

}  // namespace

std::string eval_output(const std::string& point_dir, const std::string& protocol) {
  return point_dir + "/eval/" + protocol + ".json";
}

int SweepSummary::failures() const {
  int n = 0;
  for (const auto& p : points) {
    if (!p.selected) continue;
    n += p.status == "failed";
    for (const auto& [k, v] : p.evals) n += v.rfind("failed", 0) == 0;
  }
  return n;
}

std::string SweepSummary::table() const {
  std::ostringstream os;
  size_t w = 5;
  for (const auto& p : points) w = std::max(w, p.name.size());
  char line[512];
  std::snprintf(line, sizeof line, "%-*s  %-16s  %-15s  %9s  %9s  %s\n", static_cast<int>(w), "point", "status",
                "steps", "best val", "wall", "evaluations");
  os << line;
  for (const auto& p : points) {
    std::string steps = p.stage.empty() ? "-" : p.stage + " " + std::to_string(p.steps);
    std::string best = p.best_val >= 0 ? fixed(p.best_val, 4) : "-";
    std::string evals;
    for (const auto& [k, v] : p.evals)
      evals += (evals.empty() ? "" : ", ") + k + " " + (v.rfind("failed", 0) == 0 ? "failed" : v);
    std::snprintf(line, sizeof line, "%-*s  %-16s  %-15s  %9s  %9s  %s\n", static_cast<int>(w), p.name.c_str(),
                  p.status.c_str(), steps.c_str(), best.c_str(), p.wall_s > 0 ? format_duration(p.wall_s).c_str() : "-",
                  evals.empty() ? "-" : evals.c_str());
    os << line;
    if (!p.error.empty()) os << "    " << p.error << "\n";
    for (const auto& [k, v] : p.evals)
      if (v.rfind("failed", 0) == 0) os << "    " << k << ": " << v << "\n";
  }
  return os.str();
}

Json SweepSummary::to_json(const std::string& sweep_name) const {
  Json out = Json::array();
  for (const auto& p : points)
    out.push_back({{"name", p.name},
                   {"overrides", p.overrides},
                   {"status", p.status},
                   {"stage", p.stage},
                   {"steps", p.steps},
                   {"best_val", json_number(p.best_val)},
                   {"wall_s", json_number(p.wall_s)},
                   {"error", p.error},
                   {"evals", p.evals}});
  return {{"sweep", sweep_name}, {"updated", now_text()}, {"interrupted", interrupted}, {"points", out}};
}

namespace {

/// The points' records and the first jobs: each selected point's folder and point.yaml (refused
/// where the sweep file changed since it was trained), its training or, when it has finished, its
/// evaluations; evaluations of finished points first, then training in the sweep's order.
struct SweepPlan {
  const SweepOptions& o;
  SweepSummary summary;
  std::deque<Task> queue;
  std::string point_dir(size_t i) const { return o.run_dir + "/" + summary.points[i].name; }
  /// Queues the protocols not yet run on finished point i.
  void queue_evals(size_t i) {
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
};

SweepPlan plan_sweep(const std::string& sweep_name, const std::vector<const SweepRun*>& runs,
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
    p.name = runs[i]->name;
    p.overrides = runs[i]->overrides_text();
    auto e = earlier.find(p.name);
    if (!selected[i] && e != earlier.end()) p = e->second;  // left as it was
    if (e != earlier.end()) p.evals = e->second.evals;      // protocols not asked for now stay recorded
    p.selected = selected[i];
    if (e != earlier.end()) p.wall_s = e->second.wall_s;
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
                       (p.overrides.empty() ? "" : ": " + p.overrides) + "\n" + runs[i]->config.dump(false);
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

}  // namespace

SweepSummary run_sweep(const std::string& sweep_name, const std::vector<SweepRun>& all_runs, const SweepOptions& o) {
  if (o.run_dir.empty()) throw Error(ErrorCode::kInvalidArgument, "--run-dir", "a sweep needs a run folder");
  if (o.jobs < 1) throw Error(ErrorCode::kInvalidArgument, "--jobs", "must be at least 1");
  const std::vector<const SweepRun*> runs = [&] {
    std::vector<const SweepRun*> r;
    for (const auto& run : all_runs) r.push_back(&run);
    return r;
  }();
  const std::vector<bool> selected = select_points(all_runs, o.only);
  std::error_code ec;
  fs::create_directories(o.run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, o.run_dir, "cannot create the sweep folder: " + ec.message());
  const std::string record = o.run_dir + "/sweep.json";

  const std::map<std::string, PointOutcome> earlier = read_record(record);

  SweepPlan plan = plan_sweep(sweep_name, runs, selected, earlier, o);
  SweepSummary& summary = plan.summary;
  std::deque<Task>& queue = plan.queue;
  auto point_dir = [&](size_t i) { return plan.point_dir(i); };
  auto queue_evals = [&](size_t i) { plan.queue_evals(i); };

  const int cores = o.cores > 0 ? o.cores : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  size_t tasks = queue.size();
  for (const auto& t : queue) tasks += t.protocol.empty() ? o.evals.size() : 0;  // evaluations after training
  const int slots = std::max(1, std::min<int>(o.jobs, static_cast<int>(tasks)));
  const int threads = std::max(1, cores / (slots * std::max(1, o.nproc)));
  auto save = [&] { write_json_file(record, summary.to_json(sweep_name)); };
  save();
  long trainings = 0;
  for (const auto& t : queue) trainings += t.protocol.empty();
  log::info("sweep ", sweep_name, ": ", std::count(selected.begin(), selected.end(), true), " of ",
            summary.points.size(), " point(s), ", trainings, " to train, ",
            queue.size() - static_cast<size_t>(trainings), " evaluation(s); up to ", slots, " job(s) at once, ",
            threads, " torch thread(s) per ", o.nproc > 1 ? "rank" : "job", "; logs in ", o.run_dir, "/NAME/");

  // A job is itself a supervisor (a training's launcher stops its ranks within 5 s), so the
  // sweep waits longer before it kills one that did not stop.
  ChildSupervisor sup(std::chrono::seconds(30));
  auto stopped = [&] { return sup.stop_signal() != 0; };
  std::vector<Running> running;
  auto start = [&](const Task& t) {
    PointOutcome& p = summary.points[t.point];
    const std::string dir = point_dir(t.point);
    ChildSpec spec;
    spec.env = environment();
    spec.env["OMP_NUM_THREADS"] = std::to_string(threads);
    std::string log_path;
    if (t.protocol.empty()) {
      const bool resuming = fs::exists(dir + "/vae", ec) || fs::exists(dir + "/denoiser", ec);
      spec.argv = {o.program, "train",     dir + "/point.yaml",    "--run-dir", dir, "--resume",
                   "auto",    "--threads", std::to_string(threads)};
      if (o.nproc > 1) spec.argv.insert(spec.argv.end(), {"--nproc", std::to_string(o.nproc)});
      log_path = dir + "/train.log";
      log::info("sweep: ", resuming ? "resuming " : "training ", p.name,
                resuming && !p.stage.empty() ? " from " + p.stage + " step " + std::to_string(p.steps) : "", " (log ",
                log_path, ")");
    } else {
      fs::create_directories(dir + "/eval", ec);
      spec.argv = {
          o.program, "eval", t.protocol, "--run", dir, "--out", dir + "/eval", "--threads", std::to_string(threads)};
      if (auto it = o.eval_args.find(t.protocol); it != o.eval_args.end())
        spec.argv.insert(spec.argv.end(), it->second.begin(), it->second.end());
      log_path = dir + "/eval/" + t.protocol + ".log";
      log::info("sweep: evaluating ", p.name, " with ", t.protocol, " (log ", log_path, ")");
    }
    int fd = open_log(log_path, join(spec.argv, " "));
    spec.stdout_fd = fd;
    spec.stderr_fd = fd;
    pid_t pid = -1;
    try {
      pid = sup.start(spec);
    } catch (...) {
      ::close(fd);
      throw;
    }
    ::close(fd);
    running.push_back({t, pid, std::chrono::steady_clock::now(), log_path});
  };
  auto finish = [&](const Running& r, int status) {
    PointOutcome& p = summary.points[r.task.point];
    const std::string dir = point_dir(r.task.point);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - r.start).count();
    std::string why = describe_exit(status);
    std::string tail = last_line(r.log);
    if (r.task.protocol.empty()) {
      p.wall_s += wall;
      read_progress(dir, p);
      if (status == 0 && fs::exists(dir + "/finished.json", ec)) {
        p.status = "finished";
        p.error.clear();
        p.best_val = finished_best_val(dir, p.best_val);
        log::info("sweep: ", p.name, " finished in ", format_duration(wall), ", best val ", fixed(p.best_val, 4));
        if (!stopped()) queue_evals(r.task.point);
      } else if (stopped()) {
        p.status = "interrupted";
        log::warn("sweep: ", p.name, " interrupted at ", p.stage, " step ", p.steps,
                  "; the next `effort sweep` resumes it");
      } else {
        p.status = "failed";
        p.error = "training " + why + (status == 0 ? " without finishing" : "") + (tail.empty() ? "" : ": " + tail) +
                  " (log " + r.log + ")";
        log::error("sweep: ", p.name, " failed: ", p.error);
      }
    } else {
      const bool ok = status == 0 && fs::exists(eval_output(dir, r.task.protocol), ec);
      if (ok) {
        p.evals[r.task.protocol] = "done";
        log::info("sweep: ", p.name, " ", r.task.protocol, " done in ", format_duration(wall));
      } else {
        p.evals[r.task.protocol] =
            stopped() ? "interrupted" : "failed: " + why + (tail.empty() ? "" : ": " + tail) + " (log " + r.log + ")";
        if (!stopped()) log::error("sweep: ", p.name, " ", r.task.protocol, " ", p.evals[r.task.protocol]);
      }
    }
    save();
  };

  auto last_status = std::chrono::steady_clock::now();
  bool stopping = false;
  // On an unexpected error no job outlives the sweep: the supervisor's destructor stops and reaps them.
  while (!queue.empty() || !running.empty()) {
    if (stopped() && !stopping) {
      stopping = true;
      summary.interrupted = true;
      log::warn("sweep: ", strsignal(sup.stop_signal()), "; stopping ", running.size(),
                " job(s); run the same command again to resume");
      sup.stop_all();
      queue.clear();
    }
    while (!stopping && !stopped() && !queue.empty() && static_cast<int>(running.size()) < slots) {
      Task t = queue.front();
      queue.pop_front();
      try {
        start(t);
      } catch (const Error& e) {
        PointOutcome& p = summary.points[t.point];
        if (t.protocol.empty())
          p.status = "failed", p.error = e.what();
        else
          p.evals[t.protocol] = std::string("failed: ") + e.what();
        save();
      }
    }
    // A job that cannot be waited for (it vanished) counts as failed, never as running.
    for (const auto& e : sup.reap())
      for (size_t k = 0; k < running.size(); ++k)
        if (running[k].pid == e.pid) {
          Running r = running[k];
          running.erase(running.begin() + static_cast<long>(k));
          finish(r, e.status);
          break;
        }
    auto now = std::chrono::steady_clock::now();
    if (!running.empty() && std::chrono::duration<double>(now - last_status).count() >= o.status_every_s) {
      last_status = now;
      std::vector<std::string> parts;
      for (const auto& r : running) {
        PointOutcome& p = summary.points[r.task.point];
        if (r.task.protocol.empty()) {
          read_progress(point_dir(r.task.point), p);
          parts.push_back(p.name +
                          (p.stage.empty() ? " preparing" : " " + p.stage + " step " + std::to_string(p.steps)));
        } else {
          parts.push_back(p.name + " " + r.task.protocol);
        }
      }
      log::info("sweep: running ", join(parts, "; "), "; ", queue.size(), " queued");
    }
    if (!running.empty()) ::usleep(200 * 1000);
  }
  for (auto& p : summary.points)
    if (p.selected && p.status == "not run" && summary.interrupted) p.status = "interrupted";
  save();
  return summary;
}

}  // namespace effort
