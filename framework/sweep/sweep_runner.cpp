#include "framework/sweep/sweep_runner.h"

#include "framework/sweep/slurm_sweep.h"
#include "framework/sweep/sweep_plan.h"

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

std::vector<std::string> eval_command(const SweepOptions& o, const std::string& dir, const std::string& protocol,
                                      int threads) {
  std::vector<std::string> argv = {
      o.program, "eval", protocol, "--run", dir, "--out", dir + "/eval", "--threads", std::to_string(threads)};
  if (auto it = o.eval_args.find(protocol); it != o.eval_args.end())
    argv.insert(argv.end(), it->second.begin(), it->second.end());
  return argv;
}
namespace {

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

}  // namespace

std::string eval_output(const std::string& point_dir, const std::string& protocol) {
  return point_dir + "/eval/" + protocol + ".json";
}

int SweepSummary::failures() const {
  int n = 0;
  for (const auto& p : points) {
    if (!p.selected) continue;
    n += p.status == "failed" || p.status == "cancelled";
    for (const auto& [k, v] : p.evals) n += v.rfind("failed", 0) == 0;
  }
  return n;
}

int SweepSummary::pending() const {
  int n = 0;
  for (const auto& p : points) n += p.selected && (p.status == "queued" || p.status == "running");
  return n;
}

std::string SweepSummary::table() const {
  std::ostringstream os;
  size_t w = 5, jw = 0;
  for (const auto& p : points) w = std::max(w, p.name.size()), jw = std::max(jw, p.job.size());
  // A column of Slurm job ids where the points have them.
  if (jw > 0) jw = std::max<size_t>(jw, 3);
  char line[512];
  std::snprintf(line, sizeof line, "%-*s  %-16s  %-*s%s%-15s  %9s  %9s  %s\n", static_cast<int>(w), "point", "status",
                static_cast<int>(jw), jw ? "job" : "", jw ? "  " : "", "steps", "best val", "wall", "evaluations");
  os << line;
  for (const auto& p : points) {
    std::string steps = p.stage.empty() ? "-" : p.stage + " " + std::to_string(p.steps);
    std::string best = p.best_val >= 0 ? fixed(p.best_val, 4) : "-";
    std::string evals;
    for (const auto& [k, v] : p.evals)
      evals += (evals.empty() ? "" : ", ") + k + " " + (v.rfind("failed", 0) == 0 ? "failed" : v);
    std::snprintf(line, sizeof line, "%-*s  %-16s  %-*s%s%-15s  %9s  %9s  %s\n", static_cast<int>(w), p.name.c_str(),
                  p.status.c_str(), static_cast<int>(jw), p.job.c_str(), jw ? "  " : "", steps.c_str(), best.c_str(),
                  p.wall_s > 0 ? format_duration(p.wall_s).c_str() : "-", evals.empty() ? "-" : evals.c_str());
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
                   {"job", p.job},
                   {"evals", p.evals},
                   {"eval_jobs", p.eval_jobs}});
  return {{"sweep", sweep_name}, {"updated", now_text()}, {"interrupted", interrupted}, {"points", out}};
}

namespace {}  // namespace

namespace {

SweepSummary run_local_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs, const SweepOptions& o) {
  const std::vector<bool> selected = select_points(runs, o.only);
  std::error_code ec;
  fs::create_directories(o.run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, o.run_dir, "cannot create the sweep folder: " + ec.message());
  const FileLock lock = lock_sweep_folder(o.run_dir);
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
  auto save = [&] { write_record(record, summary.to_json(sweep_name)); };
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
      spec.argv = eval_command(o, dir, t.protocol, threads);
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
    if (r.task.protocol.empty()) {
      if (end_training(p, dir, status, r.log, stopped(), wall) && !stopped()) queue_evals(r.task.point);
    } else {
      end_eval(p, dir, r.task.protocol, status, r.log, stopped(), wall);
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

}  // namespace

SweepSummary run_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs, const SweepOptions& o) {
  if (o.run_dir.empty()) throw Error(ErrorCode::kInvalidArgument, "--run-dir", "a sweep needs a run folder");
  // Under Slurm, 0 jobs leaves it to the scheduler how many points train at once.
  if (o.jobs < (o.launcher == "slurm" ? 0 : 1))
    throw Error(ErrorCode::kInvalidArgument, "--jobs", "must be at least 1");
  if (o.launcher == "slurm") return run_slurm_sweep(sweep_name, runs, o);
  if (o.launcher != "local")
    throw Error(ErrorCode::kInvalidArgument, "--launcher", "'" + o.launcher + "' is not one of local, slurm");
  if (o.slurm.nodes_per_point > 1)
    throw Error(ErrorCode::kInvalidArgument, "--nodes-per-point",
                "a point spans machines only under a scheduler: add --launcher slurm");
  return run_local_sweep(sweep_name, runs, o);
}

}  // namespace effort
