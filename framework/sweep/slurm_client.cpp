#include "framework/sweep/slurm_client.h"

#include <set>
#include <sstream>

#include "framework/core/command_output.h"
#include "framework/core/error.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"

namespace effort {
namespace {

std::string said(const CommandOutput& r) {
  std::string s = trim(r.err.empty() ? r.out : r.err);
  if (r.timed_out) return "no answer in time";
  return s.empty() ? describe_exit(r.status) : s;
}

// "KEY=value" in scontrol's one-line output.
std::string field(const std::string& line, const std::string& key) {
  const std::string padded = " " + line;
  const size_t at = padded.find(" " + key + "=");
  if (at == std::string::npos) return "";
  const size_t from = at + key.size() + 2;
  return padded.substr(from, padded.find(' ', from) - from);
}

int exit_of(const std::string& code) {
  // "2:0": the exit code, then the signal.
  if (code.empty()) return -1;
  try {
    const int status = std::stoi(code.substr(0, code.find(':')));
    const int signal = code.find(':') == std::string::npos ? 0 : std::stoi(code.substr(code.find(':') + 1));
    return signal ? 128 + signal : status;
  } catch (const std::exception&) {
    return -1;
  }
}

}  // namespace

bool SlurmJobState::active() const {
  static const std::set<std::string> ended = {"COMPLETED", "FAILED",    "CANCELLED",     "TIMEOUT",  "NODE_FAIL",
                                              "PREEMPTED", "BOOT_FAIL", "OUT_OF_MEMORY", "DEADLINE", "REVOKED"};
  return !state.empty() && !ended.count(state);
}

SlurmClient::SlurmClient() {
  for (const char* tool : {"sbatch", "squeue", "scontrol", "scancel", "sinfo"})
    if (find_program(tool).empty())
      throw Error(ErrorCode::kNotFound, "--launcher slurm",
                  std::string("no `") + tool +
                      "` on PATH: the Slurm launcher needs Slurm's client commands (Debian: slurm-client) and a "
                      "reachable cluster");
  // sacct answers only where accounting storage is configured.
  if (!find_program("sacct").empty()) {
    const CommandOutput r = run_for_output({"scontrol", "show", "config"}, 30);
    accounting_ = r.ok() && r.out.find("AccountingStorageType") != std::string::npos &&
                  r.out.find("accounting_storage/none") == std::string::npos &&
                  r.out.find("AccountingStorageType   = (null)") == std::string::npos;
  }
}

void SlurmClient::check_partition(const std::string& partition) const {
  const CommandOutput r = run_for_output({"sinfo", "-h", "-o", "%R"}, 30);
  if (!r.ok()) throw Error(ErrorCode::kUnavailable, "sinfo", said(r));
  std::vector<std::string> names;
  for (const auto& line : split(r.out, '\n'))
    if (!trim(line).empty()) names.push_back(trim(line));
  for (const auto& n : names)
    if (n == partition) return;
  throw Error(ErrorCode::kInvalidArgument, "--slurm-partition",
              "'" + partition + "' is not a partition of this cluster (partitions: " + join(names, ", ") + ")");
}

std::string SlurmClient::submit(const std::vector<std::string>& args, const std::string& script) const {
  std::vector<std::string> argv = {"sbatch", "--parsable"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back(script);
  const CommandOutput r = run_for_output(argv, 120);
  if (!r.ok()) throw Error(ErrorCode::kUnavailable, "sbatch", "the submission was refused: " + said(r));
  // --parsable: "ID" or "ID;CLUSTER".
  const std::string id = trim(r.out.substr(0, r.out.find(';')));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw Error(ErrorCode::kInternal, "sbatch", "answered '" + trim(r.out) + "', not a job id");
  return id;
}

std::map<std::string, SlurmJobState> SlurmClient::states(const std::vector<std::string>& ids) const {
  std::map<std::string, SlurmJobState> out;
  if (ids.empty()) return out;
  std::set<std::string> jobs;
  for (const auto& id : ids) jobs.insert(id.substr(0, id.find('_')));
  // -r lists a pending array's tasks one by one (ARRAY_INDEX) instead of ARRAY_[0-3].
  const CommandOutput q = run_for_output(
      {"squeue", "-h", "-r", "-o", "%i|%T|%r", "-j", join(std::vector<std::string>(jobs.begin(), jobs.end()), ",")},
      60);
  // squeue refuses a list of which no job is known any more ("Invalid job id"): none is queued.
  // Any other failure (a controller restarting) says nothing, and is not read as "ended".
  if (!q.ok() && q.err.find("Invalid job id") == std::string::npos)
    throw Error(ErrorCode::kUnavailable, "squeue", "Slurm did not say what became of the jobs: " + said(q));
  if (q.ok())
    for (const auto& line : split(q.out, '\n')) {
      const auto parts = split(trim(line), '|');
      if (parts.size() >= 2) out[parts[0]] = {parts[1], parts.size() > 2 ? parts[2] : "", -1};
    }
  for (const auto& id : ids) {
    if (out.count(id)) continue;
    const CommandOutput s = run_for_output({"scontrol", "-o", "show", "job", id}, 60);
    if (s.ok() && !trim(s.out).empty()) {
      const std::string line = trim(s.out);
      out[id] = {field(line, "JobState"), field(line, "Reason"), exit_of(field(line, "ExitCode"))};
      continue;
    }
    if (!s.ok() && s.err.find("Invalid job id") == std::string::npos)
      throw Error(ErrorCode::kUnavailable, "scontrol", "Slurm did not say what became of job " + id + ": " + said(s));
    if (!accounting_) continue;
    const CommandOutput a = run_for_output({"sacct", "-n", "-X", "-P", "-j", id, "-o", "JobID,State,ExitCode"}, 60);
    if (!a.ok()) continue;
    for (const auto& line : split(a.out, '\n')) {
      const auto parts = split(trim(line), '|');
      if (parts.size() >= 3 && parts[0] == id)
        out[id] = {split(parts[1], ' ')[0], "", exit_of(parts[2])};  // "CANCELLED by 0"
    }
  }
  return out;
}

void SlurmClient::cancel(const std::vector<std::string>& ids) const {
  if (ids.empty()) return;
  std::vector<std::string> argv = {"scancel"};
  argv.insert(argv.end(), ids.begin(), ids.end());
  const CommandOutput r = run_for_output(argv, 60);
  if (!r.ok()) throw Error(ErrorCode::kUnavailable, "scancel", said(r));
}

}  // namespace effort
