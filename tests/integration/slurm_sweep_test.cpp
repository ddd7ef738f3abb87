// `effort sweep --launcher slurm` on a real Slurm cluster the test starts (issue 24): Debian's
// munged, slurmctld and two slurmd ("nodes" node1 and node2 on this machine, each on its own
// port) from a generated slurm.conf, stopped afterwards. A 2-point tiny sweep trains through
// Slurm, one point on two nodes, equal to the local launcher for the same seeds, with a dependent
// evaluation; a point whose job is cancelled (Ctrl-C with --cancel) is resubmitted and resumes
// from its checkpoint; and each refusal is a clear error. Needs root and the daemons (tools/
// setup.sh --test installs them); under CI=true it may not skip.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "framework/core/command_output.h"
#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/core/strings.h"
#include "framework/core/subprocess.h"
#include "tests/json_schema.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// A two-node Slurm cluster on this machine for the life of the test suite.
class SlurmCluster {
 public:
  static std::string missing() {
    if (::geteuid() != 0) return "root (slurmd runs jobs as root here)";
    for (const char* tool :
         {"munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "scancel", "sinfo", "srun"})
      if (find_program(tool).empty() && find_program(std::string("/usr/sbin/") + tool).empty())
        return std::string("`") + tool + "` (tools/setup.sh --test installs slurm-wlm and munge)";
    return "";
  }

  SlurmCluster() {
    // A cluster that does not come up within its deadline (a port taken between choosing it and
    // the daemon binding it, a daemon slow under a loaded machine) is stopped and started afresh
    // on new ports; sinfo against a controller that is not there takes 9 s, so only a deadline,
    // never a count of tries, bounds the wait.
    // One deadline over every try keeps the whole start inside ctest's 600 s.
    const auto overall = std::chrono::steady_clock::now() + std::chrono::seconds(240);
    std::string why;
    for (int attempt = 1; attempt <= 3 && std::chrono::steady_clock::now() < overall; ++attempt) {
      try {
        why = start(attempt, overall);
      } catch (...) {
        stop();
        throw;
      }
      if (why.empty()) return;
      std::fprintf(stderr, "the test cluster did not come up (try %d): %s\nstarting it again on new ports\n", attempt,
                   why.c_str());
      stop();
    }
    throw std::runtime_error("the test cluster did not come up in 240 s; the last try: " + why);
  }

  ~SlurmCluster() {
    (void)run_for_output({"scancel", "--quiet", "--partition=debug"}, 30);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline && !run_for_output({"squeue", "-h"}, 10).out.empty())
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    stop();
    ::unsetenv("SLURM_CONF");
  }

  const std::string& conf() const { return conf_; }

 private:
  /// Starts munged, slurmctld and two slurmd in a fresh folder; "" once both nodes are idle, else
  /// why not, with the daemons' logs.
  std::string start(int attempt, std::chrono::steady_clock::time_point overall) {
    root_ = dir_.path() + "/try" + std::to_string(attempt);
    const std::string& d = root_;
    fs::create_directories(d + "/munge");
    fs::permissions(d + "/munge", fs::perms::owner_all);
    std::string key(1024, '\0');
    std::random_device rd;
    for (char& c : key) c = static_cast<char>(rd());
    write_file_atomic(d + "/munge/munge.key", key);
    fs::permissions(d + "/munge/munge.key", fs::perms::owner_read | fs::perms::owner_write);
    socket_ = d + "/munge/munge.socket";
    if (const std::string e =
            launch({sbin("munged"), "--force", "--socket=" + socket_, "--key-file=" + d + "/munge/munge.key",
                    "--pid-file=" + d + "/munge/munged.pid", "--log-file=" + d + "/munge/munged.log",
                    "--seed-file=" + d + "/munge/munged.seed"});
        !e.empty())
      return e;
    const std::vector<int> ports = test::free_ports(3);
    const int ctl = ports[0], n1 = ports[1], n2 = ports[2];
    if (ctl == 0) return "no free ports";
    conf_ = d + "/slurm.conf";
    for (const char* sub : {"/state", "/spool", "/log"}) fs::create_directories(d + sub);
    test::write_text(
        conf_, "ClusterName=efforttest\nSlurmctldHost=localhost(127.0.0.1)\nSlurmctldPort=" + std::to_string(ctl) +
                   "\nAuthType=auth/munge\nAuthInfo=socket=" + socket_ +
                   "\nCredType=cred/munge\nStateSaveLocation=" + d + "/state\nSlurmdSpoolDir=" + d +
                   "/spool/%n\nSlurmctldPidFile=" + d + "/slurmctld.pid\nSlurmdPidFile=" + d +
                   "/slurmd.%n.pid\nSlurmctldLogFile=" + d + "/log/slurmctld.log\nSlurmdLogFile=" + d +
                   "/log/slurmd.%n.log\n"
                   "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSchedulerType=sched/backfill\n"
                   "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\nReturnToService=2\n"
                   "SlurmUser=root\nSlurmdUser=root\nMpiDefault=none\nJobAcctGatherType=jobacct_gather/none\n"
                   "MinJobAge=600\n"
                   "NodeName=node1 NodeHostname=localhost NodeAddr=127.0.0.1 Port=" +
                   std::to_string(n1) +
                   " CPUs=1 RealMemory=1000 State=UNKNOWN\n"
                   "NodeName=node2 NodeHostname=localhost NodeAddr=127.0.0.1 Port=" +
                   std::to_string(n2) +
                   " CPUs=1 RealMemory=1000 State=UNKNOWN\n"
                   "PartitionName=debug Nodes=node1,node2 Default=YES MaxTime=INFINITE State=UP\n");
    ::setenv("SLURM_CONF", conf_.c_str(), 1);
    for (const std::vector<std::string>& daemon :
         {std::vector<std::string>{sbin("slurmctld"), "-c"}, std::vector<std::string>{sbin("slurmd"), "-N", "node1"},
          std::vector<std::string>{sbin("slurmd"), "-N", "node2"}})
      if (const std::string e = launch(daemon); !e.empty()) return e;
    const auto deadline = std::min(overall, std::chrono::steady_clock::now() + std::chrono::seconds(60));
    std::string last;
    const auto logs = [&] {
      return "\nslurmctld.log:\n" + read_or_empty(d + "/log/slurmctld.log") + "\nslurmd.node1.log:\n" +
             read_or_empty(d + "/log/slurmd.node1.log") + "\nmunged.log:\n" + read_or_empty(d + "/munge/munged.log");
    };
    const std::string where = "ports " + std::to_string(ctl) + ", " + std::to_string(n1) + ", " + std::to_string(n2);
    while (std::chrono::steady_clock::now() < deadline) {
      // A daemon that could not bind its port has exited: no need to wait out the deadline.
      for (const char* daemon : {"slurmctld", "slurmd.node1", "slurmd.node2"})
        if (const pid_t p = pid_of(d + "/" + daemon + ".pid"); p != 0 && !alive(p))
          return where + ": " + daemon + " exited" + logs();
      const CommandOutput r = run_for_output({"sinfo", "-h", "-N", "-o", "%N %t"}, 10);
      last = r.out + r.err;
      if (r.ok() && contains(r.out, "node1 idle") && contains(r.out, "node2 idle")) return "";
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return where + ": the nodes were not idle in time; sinfo: " + last + logs();
  }

  /// Stops the daemons of the last start: SIGTERM, then SIGKILL to one still there after 10 s.
  void stop() noexcept {
    const std::string& d = root_;
    for (const std::string& file :
         {d + "/slurmd.node1.pid", d + "/slurmd.node2.pid", d + "/slurmctld.pid", d + "/munge/munged.pid"}) {
      const pid_t p = pid_of(file);
      if (p == 0) continue;
      ::kill(p, SIGTERM);
      for (int i = 0; i < 100 && alive(p); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (alive(p)) ::kill(p, SIGKILL);
    }
  }

  /// The pid a daemon wrote, 0 for none or text that is not one (never 1 or a process group).
  static pid_t pid_of(const std::string& file) noexcept {
    std::string text;
    try {
      text = read_or_empty(file);
    } catch (...) {
      return 0;
    }
    char* end = nullptr;
    const long p = std::strtol(text.c_str(), &end, 10);
    return end == text.c_str() || p <= 1 ? 0 : static_cast<pid_t>(p);
  }

  /// Whether `p` runs: a daemon re-parented to a PID 1 that does not reap stays a zombie, which
  /// kill(p, 0) still finds.
  static bool alive(pid_t p) noexcept {
    if (::kill(p, 0) != 0) return false;
    std::ifstream stat("/proc/" + std::to_string(p) + "/stat");
    std::string line;
    std::getline(stat, line);
    const size_t close = line.rfind(')');
    return close == std::string::npos || close + 2 >= line.size() || line[close + 2] != 'Z';
  }

  static std::string launch(const std::vector<std::string>& argv) {
    const CommandOutput r = run_for_output(argv, 30);
    return r.ok() ? "" : argv[0] + " did not start: " + r.err + r.out;
  }
  static std::string sbin(const std::string& tool) {
    return find_program(tool).empty() ? "/usr/sbin/" + tool : find_program(tool);
  }
  static std::string read_or_empty(const std::string& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  test::TempDir dir_;
  std::string root_, conf_, socket_;
};

SlurmCluster* cluster = nullptr;
// Why the suite's cluster did not come up. gtest reports a failure inside SetUpTestSuite as a
// skip of every test (and ctest counts that as passed), so each test fails on it in SetUp.
std::string cluster_failure;

class SlurmSweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!SlurmCluster::missing().empty()) return;
    try {
      cluster = new SlurmCluster();
    } catch (const std::exception& e) {
      cluster_failure = e.what();
    }
  }
  static void TearDownTestSuite() {
    delete cluster;
    cluster = nullptr;
  }
  void SetUp() override {
    const std::string why = SlurmCluster::missing();
    if (why.empty()) {
      if (!cluster) FAIL() << "the Slurm cluster did not come up: " << cluster_failure;
      return;
    }
    if (test::in_ci()) FAIL() << "the Slurm tests need " << why << " and may not skip under CI=true";
    GTEST_SKIP() << "needs " << why;
  }
};

std::string tiny_sweep(const std::string& extra = "") {
  return "base: " + std::string(EFFORT_SOURCE_DIR) +
         "/experiments/quickstart.yaml\nname: tiny\ndata: {root: " + test::prepared_sample_data() +
         "}\ndenoiser: {dim: 32}\ntext: {dim: 16}\n"
         "train:\n  crop_frames: 48\n  vae: {steps: 6, batch_size: 4, checkpoint_every: 3}\n  denoiser: {steps: 6, "
         "batch_size: 4, checkpoint_every: 3}\n"
         "sweep:\n  mode: list\n  runs:\n    - {name: ema, set: {conditioning.type: ema}}\n"
         "    - {name: adverb, set: {conditioning: {type: adverb_text}}}\n" +
         extra;
}

Json point_of(const std::string& record, const std::string& name) {
  const Json j = read_json_file(record);
  for (const auto& p : j["points"])
    if (p["name"] == name) return p;
  return Json::object();
}

/// The losses a run logged, stage by stage, in order.
std::vector<double> losses(const std::string& run) {
  std::vector<double> out;
  for (const char* stage : {"/vae/metrics.jsonl", "/denoiser/metrics.jsonl"})
    for (const auto& line : split(read_file(run + stage), '\n')) {
      const Json j = Json::parse(line, nullptr, false);
      if (j.is_object() && j.contains("loss")) out.push_back(j["loss"].get<double>());
    }
  return out;
}

void expect_same_losses(const std::string& a, const std::string& b) {
  const auto x = losses(a), y = losses(b);
  ASSERT_EQ(x.size(), y.size()) << a << " vs " << b;
  ASSERT_FALSE(x.empty());
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(x[i], y[i], 1e-5 * std::max(1.0, std::abs(y[i]))) << i;
}

TEST_F(SlurmSweep, APointOnOneNodeAndOneOnTwoEqualTheLocalLauncherWithADependentEvaluation) {
  test::TempDir d;
  test::write_text(d / "sweep.yaml", tiny_sweep());
  test::write_text(d / "prompts.yaml", "upper: [a person waves both hands]\n");
  const std::string sweep = "sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "slurm");
  std::string out;
  ASSERT_EQ(test::run_cli(sweep +
                              " --launcher slurm --only ema --eval consistency --eval-seeds 1 --eval-steps 2 "
                              "--eval-prompts " +
                              (d / "prompts.yaml") + " --status-every 1",
                          &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "submitted as job array")) << out;
  EXPECT_TRUE(contains(out, "ema consistency done")) << out;
  ASSERT_EQ(test::run_cli(sweep + " --launcher slurm --only adverb --nodes-per-point 2", &out), 0) << out;
  EXPECT_TRUE(contains(out, "2 node(s) x 1 rank(s)")) << out;
  EXPECT_TRUE(contains(read_file(d / "slurm/adverb/train.log"), "2 ranks over Gloo")) << "trained on two nodes";
  EXPECT_TRUE(fs::exists(d / "slurm/ema/eval/consistency.json"));
  const Json ema = point_of(d / "slurm/sweep.json", "ema"), adverb = point_of(d / "slurm/sweep.json", "adverb");
  EXPECT_EQ(ema["status"], "finished");
  EXPECT_EQ(adverb["status"], "finished");
  EXPECT_TRUE(contains(ema["job"].get<std::string>(), "_0")) << ema.dump();  // an array task
  EXPECT_FALSE(ema["eval_jobs"]["consistency"].get<std::string>().empty());
  EXPECT_EQ(test::file_schema_violation(d / "slurm/sweep.json", "sweep"), "");

  // The local launcher on the same seeds: one rank for ema, two for adverb (as its two nodes).
  const std::string local = "sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "local");
  ASSERT_EQ(test::run_cli(local + " --only ema", &out), 0) << out;
  ASSERT_EQ(test::run_cli(local + " --only adverb --nproc 2", &out), 0) << out;
  expect_same_losses(d / "slurm/ema", d / "local/ema");
  expect_same_losses(d / "slurm/adverb", d / "local/adverb");

  // Run again: both finished, nothing is submitted.
  ASSERT_EQ(test::run_cli(sweep + " --launcher slurm", &out), 0) << out;
  EXPECT_FALSE(contains(out, "submitted")) << out;
  EXPECT_TRUE(contains(out, "already finished")) << out;
}

TEST_F(SlurmSweep, ACancelledPointIsResubmittedAndResumesFromItsCheckpoint) {
  test::TempDir d;
  test::write_text(d / "sweep.yaml", tiny_sweep());
  const std::string args = "sweep " + (d / "sweep.yaml") +
                           " train.vae.steps=800 train.vae.checkpoint_every=20 --run-dir " + (d / "runs") +
                           " --launcher slurm --only ema --status-every 1";
  // Waiting on its job, the sweep gets Ctrl-C with --cancel: the job is cancelled in Slurm.
  ChildSpec spec;
  spec.argv = {EFFORT_BINARY};
  for (const auto& a : split(args + " --cancel", ' ')) spec.argv.push_back(a);
  spec.env = environment();
  const int log = ::open((d / "first.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  spec.stdout_fd = spec.stderr_fd = log;
  const pid_t pid = spawn_child(spec);
  ::close(log);
  bool checkpoint = false;
  for (int i = 0; i < 600 && !checkpoint; ++i) {
    std::error_code ec;
    if (fs::exists(d / "runs/ema/vae", ec))
      for (const auto& e : fs::directory_iterator(d / "runs/ema/vae", ec))
        checkpoint = checkpoint || e.path().filename().string().rfind("ckpt-", 0) == 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(checkpoint) << read_file(d / "first.log");
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  const std::string first = read_file(d / "first.log");
  EXPECT_EQ(WEXITSTATUS(status), 130) << first;
  EXPECT_TRUE(contains(first, "cancelled")) << first;
  const std::string job = point_of(d / "runs/sweep.json", "ema")["job"];
  EXPECT_EQ(point_of(d / "runs/sweep.json", "ema")["status"], "cancelled");
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    gone = trim(run_for_output({"squeue", "-h", "-j", job.substr(0, job.find('_'))}, 10).out).empty();
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(gone) << "job " << job << " still in Slurm";

  // The same command again, waiting, and its job cancelled from outside (`scancel`, as an
  // administrator or a time limit would): the sweep says so and exits non-zero.
  spec.argv.pop_back();  // no --cancel
  const int log2 = ::open((d / "second.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  spec.stdout_fd = spec.stderr_fd = log2;
  const pid_t second = spawn_child(spec);
  ::close(log2);
  std::string resubmitted;
  for (int i = 0; i < 600; ++i) {
    resubmitted = point_of(d / "runs/sweep.json", "ema")["job"];
    if (resubmitted != job && contains(read_file(d / "runs/ema/train.log"), "vae: resumed from")) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_NE(resubmitted, job) << read_file(d / "second.log");
  EXPECT_TRUE(contains(read_file(d / "second.log"), "resubmitting ema (job " + job)) << read_file(d / "second.log");
  EXPECT_TRUE(run_for_output({"scancel", resubmitted}, 30).ok());
  ::waitpid(second, &status, 0);
  const std::string second_log = read_file(d / "second.log");
  EXPECT_EQ(WEXITSTATUS(status), 1) << second_log;
  EXPECT_TRUE(contains(second_log, "job " + resubmitted + " was cancelled")) << second_log;
  EXPECT_EQ(point_of(d / "runs/sweep.json", "ema")["status"], "cancelled");

  // Once more: resubmitted, resumed from the newest checkpoint, finished.
  std::string out;
  ASSERT_EQ(test::run_cli(args, &out), 0) << out;
  EXPECT_TRUE(contains(out, "resubmitting ema (job " + resubmitted)) << out;
  EXPECT_TRUE(contains(read_file(d / "runs/ema/train.log"), "vae: resumed from"))
      << read_file(d / "runs/ema/train.log");
  EXPECT_EQ(point_of(d / "runs/sweep.json", "ema")["status"], "finished");
  EXPECT_NE(point_of(d / "runs/sweep.json", "ema")["job"], resubmitted);
}

TEST_F(SlurmSweep, RefusalsAreClearErrors) {
  test::TempDir d;
  test::write_text(d / "sweep.yaml",
                   tiny_sweep("    - {name: missing_data, set: {data.root: " + (d / "no-such-data") + "}}\n"));
  const std::string sweep = "sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "runs") + " --launcher slurm";
  std::string out;
  EXPECT_NE(test::run_cli(sweep + " --slurm-partition gpu", &out), 0);
  EXPECT_TRUE(contains(out, "'gpu' is not a partition of this cluster (partitions: debug)")) << out;
  EXPECT_NE(test::run_cli(sweep + " --slurm-time banana", &out), 0);
  EXPECT_TRUE(contains(out, "the submission was refused: sbatch: error: Invalid --time specification")) << out;
  EXPECT_NE(test::run_command("env PATH=/nonexistent " + std::string(EFFORT_BINARY) + " " + sweep, &out), 0);
  EXPECT_TRUE(contains(out, "no `sbatch` on PATH")) << out;
  EXPECT_NE(test::run_cli("sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "runs") + " --nodes-per-point 2", &out),
            0);
  EXPECT_TRUE(contains(out, "add --launcher slurm")) << out;
  // A point that fails: its log's last lines, the others go on.
  EXPECT_EQ(test::run_cli(sweep + " --only ema,missing_data", &out), 1) << out;
  EXPECT_TRUE(contains(out, "missing_data  failed")) << out;
  EXPECT_TRUE(contains(out, "no-such-data")) << out;
  EXPECT_EQ(point_of(d / "runs/sweep.json", "ema")["status"], "finished");
}

}  // namespace
}  // namespace effort
