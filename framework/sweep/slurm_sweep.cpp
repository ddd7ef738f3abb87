#include "framework/sweep/slurm_sweep.h"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <thread>

#include "framework/core/error.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/resources.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"
#include "framework/sweep/slurm_client.h"
#include "framework/sweep/sweep_plan.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

using Clock = std::chrono::steady_clock;

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string quoted(const std::vector<std::string>& argv) {
  std::vector<std::string> q;
  for (const auto& a : argv) q.push_back(quoted(a));
  return join(q, " ");
}

/// A job this invocation watches: a point's training or one of its evaluations.
struct Watched {
  Task task;
  std::string id, log, dir, record;  // record: the exit code the job's script writes
  bool done = false;
  int unknown_polls = 0;  // polls in which Slurm knew nothing of the job and it left no exit record
  bool warned = false;    // that it cannot start as submitted
  std::optional<Clock::time_point> running_since;
};

// The lines every job of the sweep shares: its name, where Slurm writes what the script prints
// before it redirects, and the user's partition, time limit and cores per task.
std::vector<std::string> common_args(const std::string& sweep_name, const SweepOptions& o, const std::string& out) {
  std::vector<std::string> a = {"--job-name=effort-" + sweep_name, "--output=" + out,
                                "--cpus-per-task=" + std::to_string(o.slurm.cpus)};
  if (!o.slurm.partition.empty()) a.push_back("--partition=" + o.slurm.partition);
  if (!o.slurm.time.empty()) a.push_back("--time=" + o.slurm.time);
  return a;
}

// A script template of framework/sweep/slurm/ (embedded in the binary) with its @NAME@ fields
// filled; a field left unfilled is the program's error, not the user's.
std::string fill_template(const std::string& name, const std::map<std::string, std::string>& fields) {
  std::string text = resources::get("framework/sweep/slurm/" + name);
  for (const auto& [key, value] : fields) {
    const std::string mark = "@" + key + "@";
    for (size_t at = text.find(mark); at != std::string::npos; at = text.find(mark, at + value.size()))
      text.replace(at, mark.size(), value);
  }
  static const std::regex unfilled("@[A-Z_]+@");
  std::smatch m;
  if (std::regex_search(text, m, unfilled))
    throw Error(ErrorCode::kInternal, name, "the template field " + m.str() + " is left unfilled");
  return text;
}

// Where a job's script writes its exit code, beside what it ran (job ids are reused when a
// cluster's state is reset, so an old record of the same id is removed before a submission).
std::string training_record(const std::string& dir, const std::string& id) { return dir + "/slurm-exit-" + id; }
std::string eval_record(const std::string& dir, const std::string& protocol, const std::string& id) {
  return dir + "/eval/slurm-exit-" + protocol + "-" + id;
}

void remove_records(const std::string& folder, const std::string& prefix) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return;
  for (const auto& e : fs::directory_iterator(folder, ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) fs::remove(e.path(), ec);
}

std::string training_script(const SweepOptions& o, const std::string& list) {
  return fill_template("train.sh", {{"LIST", list},
                                    {"LIST_QUOTED", quoted(list)},
                                    {"THREADS", std::to_string(o.slurm.cpus)},
                                    {"TRAIN", quoted(std::vector<std::string>{o.program, "train"})}});
}

std::string eval_script(const SweepOptions& o, const std::string& dir, const std::string& protocol,
                        const std::string& log) {
  const std::vector<std::string> argv = eval_command(o, dir, protocol, o.slurm.cpus);
  return fill_template("eval.sh", {{"LOG_QUOTED", quoted(log)},
                                   {"COMMAND_LINE_QUOTED", quoted(join(argv, " "))},
                                   {"THREADS", std::to_string(o.slurm.cpus)},
                                   {"COMMAND", quoted(argv)},
                                   {"RECORD_QUOTED", quoted(eval_record(dir, protocol, ""))}});
}

std::string write_script(const std::string& path, const std::string& text) {
  write_file_atomic(path, text);
  fs::permissions(path, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
  return path;
}

std::optional<int> read_exit_record(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  try {
    return std::stoi(trim(read_file(path)));
  } catch (const std::exception&) {
    return std::nullopt;  // being written
  }
}

int wait_status_of(int exit_code) { return exit_code > 128 ? (exit_code - 128) : (exit_code & 0xff) << 8; }

bool ask_yes(const std::string& question) {
  if (!::isatty(STDIN_FILENO)) return false;
  std::fprintf(stderr, "\n%s [y/N] ", question.c_str());
  std::fflush(stderr);
  std::string answer;
  if (!std::getline(std::cin, answer)) return false;
  answer = trim(answer);
  return !answer.empty() && (answer[0] == 'y' || answer[0] == 'Y');
}

}  // namespace

SweepSummary run_slurm_sweep(const std::string& sweep_name, const std::vector<SweepRun>& runs, const SweepOptions& o) {
  if (o.slurm.cpus < 1) throw Error(ErrorCode::kInvalidArgument, "--slurm-cpus", "must be at least 1");
  if (o.slurm.nodes_per_point < 1) throw Error(ErrorCode::kInvalidArgument, "--nodes-per-point", "must be at least 1");
  const SlurmClient slurm;
  if (!o.slurm.partition.empty()) slurm.check_partition(o.slurm.partition);
  const std::vector<bool> selected = select_points(runs, o.only);
  std::error_code ec;
  fs::create_directories(o.run_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, o.run_dir, "cannot create the sweep folder: " + ec.message());
  const FileLock lock = lock_sweep_folder(o.run_dir);
  const std::string record = o.run_dir + "/sweep.json";
  SweepPlan plan = plan_sweep(sweep_name, runs, selected, read_record(record), o);
  SweepSummary& summary = plan.summary;
  auto save = [&] { write_record(record, summary.to_json(sweep_name)); };
  const std::string slurm_dir = fs::absolute(o.run_dir + "/slurm").string();
  fs::create_directories(slurm_dir, ec);
  if (ec) throw Error(ErrorCode::kIo, slurm_dir, "cannot create the folder of the sweep's scripts: " + ec.message());

  // What earlier invocations submitted and Slurm still holds is watched, not submitted again.
  std::vector<std::string> recorded;
  for (const auto& t : plan.queue) {
    const PointOutcome& p = summary.points[t.point];
    if (t.protocol.empty() && !p.job.empty()) recorded.push_back(p.job);
    for (const auto& [proto, id] : p.eval_jobs) recorded.push_back(id);
  }
  const auto earlier = slurm.states(recorded);
  auto still_active = [&](const std::string& id, const std::string& record) {
    auto it = earlier.find(id);
    return !id.empty() && it != earlier.end() && it->second.active() && !read_exit_record(record);
  };
  // Ctrl-C from here on is the sweep's to handle: a job Slurm accepted is never lost unrecorded.
  ChildSupervisor signals(std::chrono::seconds(5));

  std::vector<Watched> watched;
  std::vector<size_t> to_train;
  std::vector<Task> evals_now;
  for (const auto& t : plan.queue) {
    PointOutcome& p = summary.points[t.point];
    const std::string dir = fs::absolute(plan.point_dir(t.point)).string();
    if (t.protocol.empty()) {
      if (still_active(p.job, training_record(dir, p.job))) {
        p.status = earlier.at(p.job).state == "RUNNING" ? "running" : "queued";
        watched.push_back({t, p.job, dir + "/train.log", dir, training_record(dir, p.job)});
        log::info("sweep: ", p.name, " is ", p.status, " in Slurm as job ", p.job);
      } else {
        if (!p.job.empty())
          log::info("sweep: resubmitting ", p.name, " (job ", p.job, " ",
                    earlier.count(p.job) ? earlier.at(p.job).state : "ended", "); it resumes from its last checkpoint");
        to_train.push_back(t.point);
      }
    } else {
      evals_now.push_back(t);
    }
  }
  // Every point that trains now or is still training gets its evaluations after its training.
  std::vector<Task> after_training;
  for (const auto& w : std::vector<Watched>(watched))
    for (const auto& proto : o.evals) after_training.push_back({w.task.point, proto});

  if (!to_train.empty()) {
    const std::string stamp = std::to_string(std::time(nullptr));
    const std::string list = slurm_dir + "/train-" + stamp + ".list";
    std::string lines;
    for (size_t i : to_train) lines += fs::absolute(plan.point_dir(i)).string() + "\n";
    write_file_atomic(list, lines);
    const std::string script = write_script(slurm_dir + "/train-" + stamp + ".sh", training_script(o, list));
    for (size_t i : to_train) remove_records(fs::absolute(plan.point_dir(i)).string(), "slurm-exit-");
    std::vector<std::string> args = common_args(sweep_name, o, slurm_dir + "/slurm-%A_%a.out");
    args.push_back("--array=0-" + std::to_string(to_train.size() - 1) +
                   (o.jobs > 0 ? "%" + std::to_string(o.jobs) : ""));
    args.push_back("--nodes=" + std::to_string(o.slurm.nodes_per_point));
    args.push_back("--ntasks-per-node=" + std::to_string(o.nproc));
    const std::string array = slurm.submit(args, script);
    log::info("sweep ", sweep_name, ": ", to_train.size(), " point(s) to train submitted as job array ", array, " (",
              o.slurm.nodes_per_point, " node(s) x ", o.nproc, " rank(s) x ", o.slurm.cpus, " core(s) each; script ",
              script, ")");
    for (size_t k = 0; k < to_train.size(); ++k) {
      PointOutcome& p = summary.points[to_train[k]];
      const std::string dir = fs::absolute(plan.point_dir(to_train[k])).string();
      p.job = array + "_" + std::to_string(k);
      p.status = "queued";
      p.error.clear();
      watched.push_back({{to_train[k], ""}, p.job, dir + "/train.log", dir, training_record(dir, p.job)});
      for (const auto& proto : o.evals) after_training.push_back({to_train[k], proto});
    }
    save();
  }
  auto submit_eval = [&](const Task& t, const std::string& after) {
    PointOutcome& p = summary.points[t.point];
    auto it = p.eval_jobs.find(t.protocol);
    const std::string dir = fs::absolute(plan.point_dir(t.point)).string();
    const std::string log = dir + "/eval/" + t.protocol + ".log";
    if (it != p.eval_jobs.end() && still_active(it->second, eval_record(dir, t.protocol, it->second))) {
      watched.push_back({t, it->second, log, dir, eval_record(dir, t.protocol, it->second)});
      return;
    }
    fs::create_directories(dir + "/eval", ec);
    remove_records(dir + "/eval", "slurm-exit-" + t.protocol + "-");
    const std::string script =
        write_script(slurm_dir + "/eval-" + p.name + "-" + t.protocol + ".sh", eval_script(o, dir, t.protocol, log));
    std::vector<std::string> args = common_args(sweep_name, o, slurm_dir + "/slurm-%j.out");
    args.insert(args.end(), {"--nodes=1", "--ntasks=1"});
    // A training that fails leaves its evaluations no reason to wait: Slurm drops them.
    if (!after.empty()) args.insert(args.end(), {"--dependency=afterok:" + after, "--kill-on-invalid-dep=yes"});
    const std::string id = slurm.submit(args, script);
    p.eval_jobs[t.protocol] = id;
    p.evals[t.protocol] = "queued";
    watched.push_back({t, id, log, dir, eval_record(dir, t.protocol, id)});
    save();
  };
  for (const auto& t : evals_now) submit_eval(t, "");
  for (const auto& t : after_training) submit_eval(t, summary.points[t.point].job);
  save();

  if (o.slurm.detach || watched.empty()) {
    summary.interrupted = signals.stop_signal() != 0;
    if (!watched.empty())
      log::info("sweep ", sweep_name, ": ", watched.size(),
                " job(s) queued or running in Slurm; the same command again reports on them and resubmits what failed");
    return summary;
  }

  const double poll_s = 1;
  auto last_status = Clock::now();
  auto last_silence = Clock::now() - std::chrono::hours(1);
  auto open = [&] {
    size_t n = 0;
    for (const auto& w : watched) n += !w.done;
    return n;
  };
  log::info("sweep ", sweep_name, ": waiting for ", open(), " Slurm job(s); Ctrl-C asks whether to cancel them");
  while (open() > 0) {
    if (signals.stop_signal() != 0) {
      summary.interrupted = true;
      std::vector<std::string> live;
      for (const auto& w : watched)
        if (!w.done) live.push_back(w.id);
      const std::string ids = join(live, " ");
      if (o.slurm.cancel || ask_yes(std::to_string(live.size()) +
                                    " Slurm job(s) of this sweep are queued or running (" + ids + "). scancel them?")) {
        slurm.cancel(live);
        for (auto& w : watched)
          if (!w.done && w.task.protocol.empty()) summary.points[w.task.point].status = "cancelled";
        log::warn("sweep: cancelled ", ids, "; the same command resubmits them (they resume from their checkpoints)");
      } else {
        log::warn("sweep: left ", live.size(), " job(s) in Slurm (", ids,
                  "); the same command reports on them, `scancel ", ids, "` stops them");
      }
      save();
      return summary;
    }
    std::vector<std::string> ids;
    for (const auto& w : watched)
      if (!w.done) ids.push_back(w.id);
    std::map<std::string, SlurmJobState> states;
    try {
      states = slurm.states(ids);
    } catch (const Error& e) {
      // A controller restarting, or busy: what became of the jobs is asked again, never guessed.
      if (std::chrono::duration<double>(Clock::now() - last_silence).count() >= 60) {
        last_silence = Clock::now();
        log::warn("sweep: ", e.what(), "; asking again");
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
      continue;
    }
    bool changed = false;
    for (auto& w : watched) {
      if (w.done) continue;
      PointOutcome& p = summary.points[w.task.point];
      const std::optional<int> code = read_exit_record(w.record);
      auto it = states.find(w.id);
      const SlurmJobState st = it == states.end() ? SlurmJobState{} : it->second;
      if (!code && st.active()) {
        w.unknown_polls = 0;
        // Reasons Slurm gives a job that no node of the partition can ever take.
        if (!w.warned && (st.reason == "PartitionConfig" || st.reason == "PartitionNodeLimit" ||
                          st.reason == "PartitionTimeLimit" || st.reason == "BadConstraints")) {
          w.warned = true;
          log::warn("sweep: job ", w.id, " of ", p.name, " cannot start as submitted (Slurm: ", st.reason,
                    "): check --nodes-per-point, --nproc, --slurm-cpus, --slurm-time and --slurm-partition against "
                    "the partition, then `scancel ",
                    w.id.substr(0, w.id.find('_')), "`");
        }
        if (st.state == "RUNNING" && !w.running_since) w.running_since = Clock::now();
        const std::string now = st.state == "RUNNING" ? "running" : "queued";
        if (w.task.protocol.empty() && p.status != now) p.status = now, changed = true;
        if (!w.task.protocol.empty() && p.evals[w.task.protocol] != now) p.evals[w.task.protocol] = now, changed = true;
        continue;
      }
      // Slurm may not list a job that just ended yet while its exit record is being written.
      if (!code && st.state.empty() && ++w.unknown_polls < 5) continue;
      w.done = changed = true;
      const double wall = w.running_since ? std::chrono::duration<double>(Clock::now() - *w.running_since).count() : 0;
      const std::string how =
          st.state.empty()
              ? "is no longer known to Slurm and left no exit record"
              : "ended " + st.state + (st.reason.empty() || st.reason == "None" ? "" : " (" + st.reason + ")");
      if (w.task.protocol.empty()) {
        if (code) {
          end_training(p, w.dir, wait_status_of(*code), w.log, false, wall);
        } else if (st.state == "CANCELLED") {
          p.status = "cancelled";
          p.wall_s += wall;
          read_progress(w.dir, p);
          p.error =
              "job " + w.id + " was cancelled; the same command resubmits it and it resumes from its last checkpoint";
          log::warn("sweep: ", p.name, ": ", p.error);
        } else {
          p.status = "failed";
          p.wall_s += wall;
          read_progress(w.dir, p);
          const std::string tail = log_tail(w.log, 3);
          p.error = "job " + w.id + " " + how + (tail.empty() ? "" : ": " + tail) + " (log " + w.log + ")";
          log::error("sweep: ", p.name, " failed: ", p.error);
        }
      } else if (code) {
        end_eval(p, w.dir, w.task.protocol, wait_status_of(*code), w.log, false, wall);
      } else {
        const bool training_ok = p.status == "finished" || p.status == "already finished";
        p.evals[w.task.protocol] = training_ok ? "failed: job " + w.id + " " + how + " (log " + w.log + ")"
                                               : "not run: its training did not finish";
      }
    }
    if (changed) save();
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_status).count() >= o.status_every_s) {
      last_status = now;
      std::vector<std::string> parts;
      for (const auto& w : watched) {
        if (w.done) continue;
        PointOutcome& p = summary.points[w.task.point];
        auto it = states.find(w.id);
        const std::string where = it == states.end()              ? ""
                                  : it->second.state == "PENDING" ? " pending (" + it->second.reason + ")"
                                                                  : "";
        if (w.task.protocol.empty()) {
          read_progress(w.dir, p);
          parts.push_back(p.name + " " + w.id +
                          (p.stage.empty() ? where.empty() ? " starting" : where
                                           : " " + p.stage + " step " + std::to_string(p.steps)));
        } else {
          parts.push_back(p.name + " " + w.task.protocol + " " + w.id + where);
        }
      }
      if (!parts.empty()) log::info("sweep: ", join(parts, "; "));
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
  }
  save();
  return summary;
}

}  // namespace effort
