// Data-parallel training over Gloo, end to end through `effort train` on the real sample clips:
// 2 ranks equal 1 process, every way of starting ranks, refused mismatches, faults that end the
// job with the rank named, and checkpoints that resume anywhere.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <thread>

#include <torch/torch.h>

#include "framework/core/command_output.h"
#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"
#include "framework/distributed/dist_settings.h"
#include "framework/distributed/launcher.h"
#include "framework/motion/npy.h"
#include "framework/run/checkpoint_store.h"
#include "framework/train/trainer.h"
#include "tests/test_support.h"
#include "tests/torch/saved_weights.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

using test::run_cli;
using test::run_command;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// The largest ||a - b|| / ||b|| over the parameters, and the same over all of them at once.
/// Attention key biases are left out of the first: softmax over the keys is unchanged by adding
/// q.b to every logit, so their gradient is zero in exact arithmetic and they move only by
/// rounding noise, which Adam's normalisation scales up to the learning rate.
std::pair<double, double> relative_differences(const std::string& a, const std::string& b) {
  auto wa = test::saved_weights(a), wb = test::saved_weights(b);
  EXPECT_EQ(wa.size(), wb.size());
  double worst = 0, num = 0, den = 0;
  for (auto& [k, t] : wa) {
    if (!wb.count(k)) {
      ADD_FAILURE() << "missing " << k;
      continue;
    }
    double d = (t - wb[k]).norm().item<double>(), n = wb[k].norm().item<double>();
    num += d * d;
    den += n * n;
    if (k.size() < 8 || k.compare(k.size() - 8, 8, ".wk.bias") != 0) worst = std::max(worst, d / std::max(n, 1e-12));
  }
  return {worst, std::sqrt(num / std::max(den, 1e-30))};
}

// Only where a user must name the port up front (two machines' `--master HOST:PORT`) or for a
// master nobody answers at. Ranks started by hand bind port 0 (rank_line), as the project's
// launcher does.
int free_port() { return test::free_ports(1)[0]; }

const std::string& data_dir() { return test::prepared_sample_data(); }

std::string exp() { return std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml"; }

/// A tiny model; dropout off so that only the order of floating-point sums differs between
/// 1 and 2 ranks.
std::string tiny(long vae_steps, long denoiser_steps) {
  return " data.root=" + data_dir() +
         " denoiser.dim=32 text.dim=16 train.crop_frames=48 train.vae.steps=" + std::to_string(vae_steps) +
         " train.denoiser.steps=" + std::to_string(denoiser_steps) +
         " train.vae.batch_size=4 train.denoiser.batch_size=6 train.vae.checkpoint_every=5 "
         "train.denoiser.checkpoint_every=5"
         " train.vae.log_every=5 train.denoiser.log_every=5 denoiser.dropout=0 conditioning.attn_dropout=0 "
         "train.threads=1";
}

/// One VAE trained once and copied to d/one and d/two, then d/one's denoiser trained on one
/// process for 20 steps: what a distributed d/two is compared with.
void one_process_from_a_shared_vae(const test::TempDir& d) {
  std::string out;
  ASSERT_EQ(run_cli("train " + exp() + tiny(5, 20) + " --stage vae --run-dir " + (d / "base"), &out), 0) << out;
  fs::copy(d / "base", d / "one", fs::copy_options::recursive);
  fs::copy(d / "base", d / "two", fs::copy_options::recursive);
  ASSERT_EQ(run_cli("train " + exp() + tiny(5, 20) + " --stage denoiser --run-dir " + (d / "one"), &out), 0) << out;
}

TEST(Distributed, TwoRanksGiveTheParametersOfOneProcess) {
  test::TempDir d;
  std::string out;
  ASSERT_NO_FATAL_FAILURE(one_process_from_a_shared_vae(d));
  // Small buckets: many all-reduces overlapped with backward, launched in the same order on both ranks.
  ASSERT_EQ(run_cli("train " + exp() + tiny(5, 20) +
                        " distributed.bucket_mb=0.02 --stage denoiser --nproc 2 --run-dir " + (d / "two"),
                    &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "[rank 0]")) << out;
  EXPECT_TRUE(contains(out, "[rank 1]")) << out;
  // No port probed and reused: rank 0 bound port 0 and the others were told the port it got.
  EXPECT_TRUE(contains(out, "rendezvous TCPStore 127.0.0.1 on a port rank 0 binds")) << out;
  EXPECT_TRUE(contains(out, "rendezvous TCPStore 127.0.0.1:")) << out;
  EXPECT_FALSE(contains(out, "rendezvous TCPStore 127.0.0.1:0\n")) << out;
  EXPECT_FALSE(contains(out, "[rank 1] [effort info] denoiser")) << "only rank 0 draws the progress line\n" << out;
  auto [per_tensor, overall] =
      relative_differences(d / "one/denoiser/ckpt-00000020/model.pt", d / "two/denoiser/ckpt-00000020/model.pt");
  EXPECT_LT(per_tensor, 1e-5);
  EXPECT_LT(overall, 1e-6);
  EXPECT_GT(overall, 0.0) << "suspicious: two ranks reproduced every bit (was the second run distributed?)";
  // And the parameters moved, by far more than that, over the last 5 steps.
  EXPECT_GT(
      relative_differences(d / "one/denoiser/ckpt-00000020/model.pt", d / "one/denoiser/ckpt-00000015/model.pt").second,
      1e-4);
  // The logged losses are the global batch's.
  std::string m1 = read_file(d / "one/denoiser/metrics.jsonl"), m2 = read_file(d / "two/denoiser/metrics.jsonl");
  EXPECT_TRUE(contains(m2, "\"ranks\":2")) << m2;
  auto val_of = [](const std::string& m) { return std::stod(m.substr(m.rfind("\"val_loss\":") + 11)); };
  EXPECT_NEAR(val_of(m1), val_of(m2), 1e-4 * val_of(m1));

  // A checkpoint written by 2 ranks resumes on 1 process and on 3.
  ASSERT_EQ(run_cli("train " + exp() + tiny(5, 25) + " --stage denoiser --run-dir " + (d / "two"), &out), 0) << out;
  EXPECT_TRUE(contains(out, "resumed from")) << out;
  EXPECT_TRUE(fs::exists(d / "two/denoiser/ckpt-00000025/model.pt"));
  ASSERT_EQ(run_cli("train " + exp() + tiny(5, 30) + " --stage denoiser --nproc 3 --run-dir " + (d / "two"), &out), 0)
      << out;
  EXPECT_TRUE(contains(out, "resumed from")) << out;
  EXPECT_TRUE(fs::exists(d / "two/denoiser/ckpt-00000030/model.pt"));
}

TEST(Distributed, FileStoreAndTwoNodeLaunchersOnLoopback) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli("train " + exp() + tiny(5, 5) + " --nproc 2 --store file --run-dir " + (d / "file"), &out), 0)
      << out;
  EXPECT_TRUE(contains(out, "FileStore")) << out;
  EXPECT_TRUE(fs::exists(d / "file/denoiser/ckpt-00000005/model.pt"));

  // Two "machines" of one rank each: the same command twice, node ranks 0 and 1.
  std::string node = std::string(EFFORT_BINARY) + " train " + exp() + tiny(5, 5) +
                     " --nproc 1 --nnodes 2 --master 127.0.0.1:" + std::to_string(free_port()) + " --run-dir " +
                     (d / "nodes") + " --node-rank ";
  std::string cmd = "(" + node + "1 > " + (d / "n1.log") + " 2>&1 & p=$!; " + node + "0 > " + (d / "n0.log") +
                    " 2>&1; a=$?; wait $p; b=$?; echo codes $a $b)";
  ASSERT_EQ(run_command(cmd, &out), 0) << out;
  EXPECT_TRUE(contains(out, "codes 0 0")) << out << read_file(d / "n0.log") << read_file(d / "n1.log");
  EXPECT_TRUE(contains(read_file(d / "n1.log"), "[rank 1]"));
  EXPECT_TRUE(fs::exists(d / "nodes/denoiser/ckpt-00000005/model.pt"));
}

/// Shell lines for ranks started by hand, as torchrun would (RANK, WORLD_SIZE, MASTER_ADDR,
/// MASTER_PORT): rank 0 binds its store to port 0 and writes the port it got to `d`/port (as our
/// launcher has it do), and `$PORT` is that port once `wait_port` has run, so no port is probed
/// and reused.
std::string rank_line(const test::TempDir& d, int r, int world, const std::string& args) {
  // EFFORT_BLAS=keep: no kernel measurement before the rendezvous, whose timeouts are short here.
  return "EFFORT_BLAS=keep RANK=" + std::to_string(r) + " WORLD_SIZE=" + std::to_string(world) +
         " LOCAL_RANK=" + std::to_string(r) + " LOCAL_WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 " +
         (r == 0 ? "MASTER_PORT=0 EFFORT_STORE_PORT_FILE=" + (d / "port") : std::string("MASTER_PORT=$PORT")) + " " +
         EFFORT_BINARY + " train " + args;
}
std::string wait_port(const test::TempDir& d) {
  return "for i in $(seq 600); do [ -s " + (d / "port") + " ] && break; sleep 0.1; done; PORT=$(cat " + (d / "port") +
         "); ";
}

std::string by_hand(const test::TempDir& d, const std::string& args0, const std::string& args1, int world = 2) {
  std::string out;
  run_command("(" + rank_line(d, 0, world, args0) + " > " + (d / "r0.log") + " 2>&1 & p=$!; " + wait_port(d) +
                  rank_line(d, 1, world, args1) + " > " + (d / "r1.log") +
                  " 2>&1; b=$?; wait $p; a=$?; echo codes $a $b)",
              &out);
  return out + read_file(d / "r0.log") + read_file(d / "r1.log");
}

TEST(Distributed, RanksStartedByHandWithTorchrunVariables) {
  test::TempDir d;
  std::string args = exp() + tiny(5, 5) + " --run-dir " + (d / "run");
  std::string out = by_hand(d, args, args);
  EXPECT_TRUE(contains(out, "codes 0 0")) << out;
  EXPECT_TRUE(contains(out, "[effort info rank 0] denoiser"))
      << "a rank not started by effort's launcher names itself\n"
      << out;
  EXPECT_TRUE(fs::exists(d / "run/denoiser/ckpt-00000005/model.pt"));
}

TEST(Distributed, ADifferentConfigOnOneRankIsRefused) {
  test::TempDir d;
  std::string args = exp() + tiny(5, 5) + " --run-dir " + (d / "run");
  std::string out = by_hand(d, args, args + " train.vae.lr=0.005");
  EXPECT_TRUE(contains(out, "codes 2 2")) << out;
  EXPECT_TRUE(contains(
      out, "the resolved experiment config (with --stage and --resume) differs between ranks: rank 1 disagree"))
      << out;
}

TEST(Distributed, RendezvousErrorsAreClear) {
  test::TempDir d;
  std::string args = exp() + tiny(5, 5) + " --dist-timeout 5 --run-dir " + (d / "run");
  std::string out;
  // A port already in use.
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ::listen(fd, 1);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  int busy = ntohs(a.sin_port);
  EXPECT_EQ(run_command("EFFORT_BLAS=keep RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" +
                            std::to_string(busy) + " " + EFFORT_BINARY + " train " + args,
                        &out),
            1);
  EXPECT_TRUE(contains(out, "cannot host the rendezvous")) << out;
  ::close(fd);
  // A master nobody answers at.
  EXPECT_EQ(run_command("EFFORT_BLAS=keep RANK=1 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" +
                            std::to_string(free_port()) + " " + EFFORT_BINARY + " train " + args,
                        &out),
            1);
  EXPECT_TRUE(contains(out, "cannot reach the rendezvous")) << out;
  // A world size that does not match the ranks started.
  out = by_hand(d, args, args, 3);
  EXPECT_TRUE(contains(out, "only 2 of WORLD_SIZE=3 ranks joined")) << out;
  EXPECT_TRUE(contains(out, "missing: rank 2")) << out;
  // A rank outside the world, and flags out of range.
  EXPECT_EQ(run_command("RANK=2 WORLD_SIZE=2 MASTER_PORT=1234 " + std::string(EFFORT_BINARY) + " train " + args, &out),
            1);
  EXPECT_TRUE(contains(out, "RANK: 2 is outside [0, WORLD_SIZE=2)")) << out;
  EXPECT_EQ(run_cli("train " + args + " --nproc 0", &out), 1);
  EXPECT_TRUE(contains(out, "--nproc: 0 is outside the allowed range [1, 1024]")) << out;
  EXPECT_EQ(run_cli("train " + args + " --nnodes 2", &out), 1);
  EXPECT_TRUE(contains(out, "needs --master HOST:PORT")) << out;
  EXPECT_EQ(run_cli("train " + args + " --nproc 2 --master nocolon", &out), 1);
  EXPECT_TRUE(contains(out, "'nocolon' is not HOST:PORT")) << out;
  // A global batch smaller than the number of ranks.
  EXPECT_EQ(run_cli("train " + args + " train.vae.batch_size=1 --nproc 2", &out), 2);
  EXPECT_TRUE(contains(out, "must be at least the number of ranks (2)")) << out;
}

/// Shell that sets K to the pid of the launcher $L's child with RANK=1 in its environment.
std::string rank1_of_launcher() {
  return "K=; for c in $(pgrep -P $L); do tr '\\0' '\\n' < /proc/$c/environ | grep -qx RANK=1 && K=$c; done; [ -n "
         "\"$K\" ] || echo no-rank-1;";
}

/// Starts `effort train ARGS` (a launcher) in the background, waits for `checkpoint` to appear,
/// sends `signal` to rank 1 and waits for the launcher; returns the shell's output ("launcher
/// STATUS") and the seconds it took, with the job's log in `log`.
std::pair<std::string, double> signal_rank1(const std::string& args, const std::string& checkpoint,
                                            const std::string& signal, const std::string& log) {
  std::string out;
  auto t0 = std::chrono::steady_clock::now();
  std::string cmd = "(" + std::string(EFFORT_BINARY) + " train " + args + " > " + log + " 2>&1 & L=$!; " +
                    "for i in $(seq 600); do [ -d " + checkpoint + " ] && break; sleep 0.1; done; " +
                    rank1_of_launcher() + " kill -" + signal + " $K; wait $L; echo launcher $?)";
  EXPECT_EQ(run_command(cmd, &out), 0) << out;
  return {out, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

/// The newest complete checkpoint of a failed job's denoiser resumes on one process.
void expect_resumes_on_one_process(const std::string& run) {
  const std::string last = CheckpointStore::newest_complete(run + "/denoiser");
  ASSERT_FALSE(last.empty());
  const long step = std::stol(fs::path(last).filename().string().substr(5));
  std::string out;
  ASSERT_EQ(
      run_cli("train " + exp() + tiny(5, step + 5) + " train.denoiser.checkpoint_every=20 --run-dir " + run, &out), 0)
      << out;
  EXPECT_TRUE(contains(out, "resumed from " + last)) << out;
}

TEST(Distributed, AKilledRankEndsTheJobAndTheLastCheckpointResumesOnOneProcess) {
  test::TempDir d;
  std::string args = exp() + tiny(5, 100000) +
                     " train.denoiser.checkpoint_every=20 --dist-timeout 20 --nproc 2 --run-dir " + (d / "run");
  std::string log = d / "job.log", out;
  // The launcher in the background; rank 1 is killed once checkpoints exist.
  auto [shell, took] = signal_rank1(args, d / "run/denoiser/ckpt-00000040", "9", log);
  std::string job = read_file(log);
  EXPECT_TRUE(contains(shell, "launcher 137")) << shell << job;
  EXPECT_TRUE(contains(job, "launcher: rank 1 was killed by signal 9")) << job;
  EXPECT_TRUE(contains(job, "rank 1 stopped")) << "rank 0 names the rank that died\n" << job;
  EXPECT_LT(took, 120.0) << job;
  expect_resumes_on_one_process(d / "run");
}

// The launcher stopped by SIGTERM or SIGINT (a user's Ctrl-C): its ranks stop with it, none is
// left behind, and `--resume auto` continues from the newest complete checkpoint.
TEST(Distributed, AStoppedLauncherLeavesNoRankAndTheRunResumes) {
  for (const char* sig : {"TERM", "INT"}) {
    test::TempDir d;
    const std::string run = d / "run";
    const std::string args = exp() + tiny(5, 100000) + " train.denoiser.checkpoint_every=20 --nproc 2 --run-dir " + run;
    std::string out;
    const std::string cmd = "(" + std::string(EFFORT_BINARY) + " train " + args + " > " + (d / "job.log") +
                            " 2>&1 & L=$!; " + "for i in $(seq 900); do [ -d " + run +
                            "/denoiser/ckpt-00000020 ] && break; sleep 0.1; done; " + "kill -" + sig +
                            " $L; wait $L; echo launcher $?; " +
                            // Every effort process of this run, ranks included, has the run folder on its
                            // command line (anchored, so this shell's own line does not count).
                            "for i in $(seq 100); do pgrep -f '^" + EFFORT_BINARY + " .*--run-dir " + run +
                            "' > /dev/null || break; sleep 0.1; done; " + "pgrep -fa '^" + EFFORT_BINARY +
                            " .*--run-dir " + run + "' && echo orphans || echo no-orphans)";
    ASSERT_EQ(run_command(cmd, &out), 0) << out;
    const std::string job = read_file(d / "job.log");
    EXPECT_TRUE(contains(out, "no-orphans")) << sig << "\n" << out << job;
    EXPECT_FALSE(contains(out, "launcher 0\n")) << sig << "\n" << out;
    EXPECT_TRUE(contains(job, "stopping ranks")) << sig << "\n" << job;
    const std::string last = CheckpointStore::newest_complete(run + "/denoiser");
    ASSERT_FALSE(last.empty()) << job;
    const long step = std::stol(fs::path(last).filename().string().substr(5));
    ASSERT_EQ(
        run_cli("train " + exp() + tiny(5, step + 2) + " train.denoiser.checkpoint_every=20 --nproc 2 --run-dir " + run,
                &out),
        0)
        << out;
    EXPECT_TRUE(contains(out, "resumed from " + last)) << out;
  }
}

// Rank 0 hosts the store: when it dies the others cannot ask anyone, and each must still end with
// an error naming rank 0 within distributed.timeout_s. Ranks by hand, so no launcher stops them.
TEST(Distributed, WhenRankZeroDiesTheOthersEndNamingIt) {
  test::TempDir d;
  const std::string args =
      exp() + tiny(5, 100000) + " train.denoiser.checkpoint_every=20 --dist-timeout 8 --run-dir " + (d / "run");
  std::string out;
  auto t0 = std::chrono::steady_clock::now();
  const std::string cmd = "(" + rank_line(d, 0, 2, args) + " > " + (d / "r0.log") + " 2>&1 & P0=$!; " + wait_port(d) +
                          rank_line(d, 1, 2, args) + " > " + (d / "r1.log") + " 2>&1 & P1=$!; " +
                          "for i in $(seq 900); do [ -d " + (d / "run/denoiser/ckpt-00000020") +
                          " ] && break; sleep 0.1; done; " + "kill -9 $P0; wait $P1; echo rank1 $?)";
  ASSERT_EQ(run_command(cmd, &out), 0) << out;
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string r1 = read_file(d / "r1.log");
  EXPECT_FALSE(contains(out, "rank1 0")) << "rank 1 must fail, not finish\n" << out << r1;
  EXPECT_TRUE(contains(r1, "rank 0 stopped")) << "rank 1 names rank 0\n" << r1;
  EXPECT_LT(took, 120.0) << r1;
}

TEST(Distributed, AHungRankEndsTheJobWithinTheTimeoutNamingIt) {
  test::TempDir d;
  std::string args = exp() + tiny(5, 100000) +
                     " train.denoiser.checkpoint_every=20 --dist-timeout 4 --nproc 2 --run-dir " + (d / "run");
  std::string log = d / "job.log";
  // SIGSTOP: the rank neither exits nor answers, its heartbeat included.
  auto [shell, took] = signal_rank1(args, d / "run/denoiser/ckpt-00000020", "STOP", log);
  std::string job = read_file(log);
  EXPECT_TRUE(contains(shell, "launcher 1\n")) << shell << job;
  EXPECT_TRUE(contains(job, "rank 1 stopped (no heartbeat")) << job;
  EXPECT_TRUE(contains(job, "stopping ranks 1 still running")) << job;
  EXPECT_LT(took, 90.0) << job;
}

TEST(Doctor, ReportsTheKernelAndMeasuresEveryCandidateInAChild) {
  std::string out;
  test::TempDir cache;
  const std::string env = "XDG_CACHE_HOME=" + cache.path() + " ";
  ASSERT_EQ(run_cli("doctor --probe-matmul", &out), 0) << out;
  double gflops = 0;
  ASSERT_EQ(std::sscanf(out.c_str(), "gflops %lf core", &gflops), 1) << out;
  EXPECT_GT(gflops, 0.1);
  ASSERT_EQ(run_command(env + EFFORT_BINARY + " doctor", &out), 0) << out;
  for (const char* part : {"cores:", "torch threads:", "BLAS kernel:", "matmul here:", "(unset: automatic)", "GFLOP/s"})
    EXPECT_TRUE(contains(out, part)) << part << "\n" << out;
  EXPECT_TRUE(contains(out, "set: export OPENBLAS_CORETYPE=") || contains(out, "nothing to set")) << out;
  // Training says which kernel it runs under, in one line.
  test::TempDir d;
  ASSERT_EQ(
      run_command(env + EFFORT_BINARY + " train " + exp() + tiny(5, 5) + " --stage vae --run-dir " + (d / "run"), &out),
      0)
      << out;
  EXPECT_TRUE(contains(out, "[effort info] BLAS: ")) << out;
  // The doctor's measurement is what training starts from, unless the user has set the variable.
  if (!std::getenv("OPENBLAS_CORETYPE")) {
    EXPECT_TRUE(contains(out, "cached in " + cache.path())) << out;
  }
}

/// Two "machines" on one: network namespaces with their own stacks, joined by a veth pair with
/// private addresses, made for a test and removed after it.
class TwoNetworkStacks {
 public:
  /// What is missing to make them ("" when nothing is): root and iproute2's `ip netns`.
  static std::string missing() {
    if (::geteuid() != 0) return "root";
    if (find_program("ip").empty()) return "`ip` (iproute2; tools/setup.sh --test installs it)";
    const std::string probe = "effprobe" + std::to_string(::getpid());
    const CommandOutput r = run_for_output({"ip", "netns", "add", probe}, 10);
    if (!r.ok()) return "network namespaces (`ip netns add` said: " + r.err + ")";
    (void)run_for_output({"ip", "netns", "del", probe}, 10);
    return "";
  }
  TwoNetworkStacks() {
    const std::string id = std::to_string(::getpid() % 100000);
    const std::string net = "10.233." + std::to_string(::getpid() % 250) + ".";
    for (int k = 0; k < 2; ++k) {
      ns_[k] = "eff" + id + "n" + std::to_string(k);
      veth_[k] = "eff" + id + "v" + std::to_string(k);
      addr_[k] = net + std::to_string(k + 1);
    }
    try {
      ip({"netns", "add", ns_[0]});
      ip({"netns", "add", ns_[1]});
      ip({"link", "add", veth_[0], "type", "veth", "peer", "name", veth_[1]});
      for (int k = 0; k < 2; ++k) {
        ip({"link", "set", veth_[k], "netns", ns_[k]});
        ip({"-n", ns_[k], "addr", "add", addr_[k] + "/24", "dev", veth_[k]});
        ip({"-n", ns_[k], "link", "set", veth_[k], "up"});
        ip({"-n", ns_[k], "link", "set", "lo", "up"});
      }
    } catch (...) {
      remove();  // a half-made pair is not left behind
      throw;
    }
  }
  ~TwoNetworkStacks() { remove(); }
  /// The prefix that runs a command line on machine k.
  std::string on(int k) const { return "ip netns exec " + ns_[k] + " "; }
  const std::string& address(int k) const { return addr_[k]; }
  /// Takes machine 0's end of the link down: packets vanish, no connection is reset.
  void cut() const { ip({"-n", ns_[0], "link", "set", veth_[0], "down"}); }

 private:
  static void ip(std::vector<std::string> args) {
    args.insert(args.begin(), "ip");
    const CommandOutput r = run_for_output(args, 10);
    if (!r.ok()) throw std::runtime_error(join(args, " ") + ": " + r.err);
  }
  void remove() const {
    for (const auto& n : ns_) (void)run_for_output({"ip", "netns", "del", n}, 10);  // the veth pair goes with them
    (void)run_for_output({"ip", "link", "del", veth_[0]}, 10);  // where it was made but not yet moved
  }
  std::string ns_[2], veth_[2], addr_[2];
};

/// Skips, or fails under CI, where namespaces cannot be made.
#define NEEDS_NETWORK_NAMESPACES()                                                              \
  do {                                                                                          \
    const std::string why = TwoNetworkStacks::missing();                                        \
    if (!why.empty()) {                                                                         \
      if (test::in_ci()) FAIL() << "needs " << why << "; under CI=true this test may not skip"; \
      GTEST_SKIP() << "needs " << why;                                                          \
    }                                                                                           \
  } while (0)

/// `node K` of a two-machine job, on its own network stack, rank 0's machine the master.
std::string node_line(const TwoNetworkStacks& net, int k, const std::string& args) {
  return net.on(k) + "env EFFORT_BLAS=keep " + EFFORT_BINARY + " train " + args + " --nnodes 2 --node-rank " +
         std::to_string(k) + " --master " + net.address(0) + ":29400";
}

TEST(Distributed, TrainingOnTwoNetworkStacksEqualsOneProcess) {
  NEEDS_NETWORK_NAMESPACES();
  TwoNetworkStacks net;
  test::TempDir d;
  std::string out;
  ASSERT_NO_FATAL_FAILURE(one_process_from_a_shared_vae(d));
  const std::string args =
      exp() + tiny(5, 20) + " distributed.bucket_mb=0.02 --stage denoiser --run-dir " + (d / "two");
  ASSERT_EQ(
      run_command("(" + node_line(net, 1, args) + " > " + (d / "n1.log") + " 2>&1 & p=$!; " + node_line(net, 0, args) +
                      " > " + (d / "n0.log") + " 2>&1; a=$?; wait $p; b=$?; echo codes $a $b)",
                  &out),
      0)
      << out;
  const std::string logs = read_file(d / "n0.log") + read_file(d / "n1.log");
  ASSERT_TRUE(contains(out, "codes 0 0")) << out << logs;
  EXPECT_TRUE(contains(logs, "rendezvous TCPStore " + net.address(0) + ":29400")) << logs;
  auto [per_tensor, overall] =
      relative_differences(d / "one/denoiser/ckpt-00000020/model.pt", d / "two/denoiser/ckpt-00000020/model.pt");
  EXPECT_LT(per_tensor, 1e-5);
  EXPECT_LT(overall, 1e-6);
  EXPECT_GT(overall, 0.0) << "suspicious: two machines reproduced every bit (was it distributed?)";
}

TEST(Distributed, ACutLinkEndsBothMachinesWithinTheTimeoutNamingTheLostNodeAndTheRunResumes) {
  NEEDS_NETWORK_NAMESPACES();
  TwoNetworkStacks net;
  test::TempDir d;
  const int timeout_s = 10;
  const std::string args = exp() + tiny(5, 100000) + " train.denoiser.checkpoint_every=20 --dist-timeout " +
                           std::to_string(timeout_s) + " --run-dir " + (d / "run");
  // Each machine's end time, in seconds after the cut.
  const std::string cmd = "(" + node_line(net, 0, args) + " > " + (d / "n0.log") + " 2>&1 & P0=$!; " +
                          node_line(net, 1, args) + " > " + (d / "n1.log") + " 2>&1 & P1=$!; " +
                          "for i in $(seq 1200); do [ -d " + (d / "run/denoiser/ckpt-00000020") +
                          " ] && break; sleep 0.1; done; touch " + (d / "cut") + "; while [ ! -f " + (d / "go") +
                          " ]; do sleep 0.01; done; t0=$(date +%s%N); wait $P0; a=$?; t1=$(date +%s%N); wait $P1; "
                          "b=$?; t2=$(date +%s%N); echo codes $a $b ms $(( (t1 - t0) / 1000000 )) $(( (t2 - t0) / "
                          "1000000 )))";
  auto job = std::async(std::launch::async, [&] {
    std::string out;
    run_command(cmd, &out);
    return out;
  });
  for (int i = 0; i < 1500 && !fs::exists(d / "cut"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(fs::exists(d / "cut")) << read_file(d / "n0.log");
  net.cut();
  test::write_text(d / "go", "");
  const std::string out = job.get();
  const std::string n0 = read_file(d / "n0.log"), n1 = read_file(d / "n1.log");
  EXPECT_TRUE(contains(out, "codes 1 1")) << "both machines fail, neither finishes\n" << out << n0 << n1;
  EXPECT_TRUE(contains(n0, "rank 1 (node 1) stopped")) << n0;
  EXPECT_TRUE(contains(n1, "rank 0 (node 0) stopped (the rendezvous store it hosts at " + net.address(0))) << n1;
  long ms0 = -1, ms1 = -1;
  const size_t at = out.find(" ms ");
  if (at != std::string::npos) std::sscanf(out.c_str() + at, " ms %ld %ld", &ms0, &ms1);
  // Within timeout_s, and a step still being computed when the link went (2 s at most here).
  EXPECT_GE(ms0, 0) << out;
  EXPECT_LT(ms0, (timeout_s + 2) * 1000) << out;
  EXPECT_LT(ms1, (timeout_s + 2) * 1000) << out;
  std::printf("machines ended %ld ms and %ld ms after the cut (distributed.timeout_s %d)\n", ms0, ms1, timeout_s);
  expect_resumes_on_one_process(d / "run");
}

TEST(DistSettings, ATaskOfASlurmStepIsARankBySlurmsVariables) {
  EXPECT_EQ(first_slurm_host("node[1-2],gpu7"), "node1");
  EXPECT_EQ(first_slurm_host("node[07-09,12]"), "node07");
  EXPECT_EQ(first_slurm_host("login3,node[1-4]"), "login3");
  EXPECT_EQ(first_slurm_host("rack[2-3]n[5-6]"), "rack2n5");
  EXPECT_EQ(slurm_tasks_on_node("2(x3),1", 0), 2);
  EXPECT_EQ(slurm_tasks_on_node("2(x3),1", 2), 2);
  EXPECT_EQ(slurm_tasks_on_node("2(x3),1", 3), 1);
  EXPECT_THROW(slurm_tasks_on_node("2(x3),1", 4), Error);
  Config c = Config::load(exp());
  validate_experiment(c);
  // As srun sets them for task 3 of 4 (two per node) of job 4711, second node.
  const std::map<std::string, std::string> step = {{"SLURM_STEP_ID", "0"},
                                                   {"SLURM_PROCID", "3"},
                                                   {"SLURM_STEP_NUM_TASKS", "4"},
                                                   {"SLURM_LOCALID", "1"},
                                                   {"SLURM_NODEID", "1"},
                                                   {"SLURM_STEP_TASKS_PER_NODE", "2(x2)"},
                                                   {"SLURM_STEP_NODELIST", "node[3-4]"},
                                                   {"SLURM_JOB_ID", "4711"}};
  DistSettings s = resolve_dist_settings(c, step, {});
  EXPECT_TRUE(s.rank_process);
  EXPECT_EQ(s.rank, 3);
  EXPECT_EQ(s.world_size, 4);
  EXPECT_EQ(s.local_rank, 1);
  EXPECT_EQ(s.local_world_size, 2);
  EXPECT_EQ(s.master(), "node3:24711");  // 20000 + 4711 % 10000
  // MASTER_ADDR and MASTER_PORT (the batch script's) and torchrun's RANK come first.
  auto with = step;
  with["MASTER_ADDR"] = "10.1.2.3";
  with["MASTER_PORT"] = "29500";
  EXPECT_EQ(resolve_dist_settings(c, with, {}).master(), "10.1.2.3:29500");
  with["RANK"] = "0";
  with["WORLD_SIZE"] = "1";
  EXPECT_EQ(resolve_dist_settings(c, with, {}).world_size, 1);
  // The batch script itself (no step) is not a rank: it would wait for peers that never come.
  auto batch = step;
  batch.erase("SLURM_STEP_ID");
  EXPECT_FALSE(resolve_dist_settings(c, batch, {}).rank_process);
}

TEST(DistSettings, EnvironmentAndFlagsOverTheExperimentBlock) {
  Config c = Config::load(exp());
  c.apply_override("distributed.nproc=3");
  c.apply_override("distributed.master=10.0.0.5:29400");
  c.apply_override("distributed.timeout_s=30");
  validate_experiment(c);
  DistSettings s = resolve_dist_settings(c, {}, {});
  EXPECT_EQ(s.nproc, 3);
  EXPECT_EQ(s.master(), "10.0.0.5:29400");
  EXPECT_TRUE(s.launcher());
  EXPECT_FALSE(s.distributed());
  // torchrun's variables make the process a rank, and beat the block.
  s = resolve_dist_settings(c,
                            {{"RANK", "1"},
                             {"WORLD_SIZE", "4"},
                             {"LOCAL_RANK", "1"},
                             {"LOCAL_WORLD_SIZE", "2"},
                             {"MASTER_ADDR", "h"},
                             {"MASTER_PORT", "123"}},
                            {});
  EXPECT_EQ(s.rank, 1);
  EXPECT_EQ(s.world_size, 4);
  EXPECT_EQ(s.local_world_size, 2);
  EXPECT_EQ(s.master(), "h:123");
  EXPECT_FALSE(s.launcher());
  EXPECT_TRUE(s.distributed());
  // Flags beat both.
  s = resolve_dist_settings(c, {{"MASTER_PORT", "123"}},
                            {{"master", "[::1]:7"}, {"nproc", "2"}, {"dist-timeout", "5"}, {"store", "file"}});
  EXPECT_EQ(s.master_addr, "::1");
  EXPECT_EQ(s.master_port, 7);
  EXPECT_EQ(s.nproc, 2);
  EXPECT_DOUBLE_EQ(s.timeout_s, 5);
  EXPECT_EQ(s.store, "file");
  // Bad values name the variable or flag.
  EXPECT_EQ(test::error_of([&] {
              resolve_dist_settings(c, {{"RANK", "x"}, {"WORLD_SIZE", "2"}}, {});
            }),
            "RANK: expected an integer, got 'x'");
  EXPECT_EQ(test::error_of([&] {
              resolve_dist_settings(c, {{"RANK", "0"}}, {});
            }),
            "WORLD_SIZE: RANK is set but WORLD_SIZE is not");
  EXPECT_EQ(test::error_of([&] {
              resolve_dist_settings(c, {}, {{"dist-timeout", "0"}});
            }),
            "--dist-timeout: 0 s is outside the allowed range [1, 86400]");
  EXPECT_EQ(test::error_of([&] {
              resolve_dist_settings(c, {}, {{"node-rank", "3"}, {"nnodes", "2"}});
            }),
            "--node-rank: 3 must be below --nnodes 2");
  // Several machines over a shared FileStore need its path, not a --master.
  Config plain = Config::load(exp());
  validate_experiment(plain);
  s = resolve_dist_settings(
      plain, {}, {{"nnodes", "2"}, {"node-rank", "1"}, {"store", "file"}, {"store-file", "/shared/job/store"}});
  EXPECT_EQ(s.store_file, "/shared/job/store");
  EXPECT_EQ(s.nnodes, 2);
  EXPECT_NE(test::error_of([&] {
              resolve_dist_settings(plain, {}, {{"nnodes", "2"}, {"store", "tcp"}});
            }).find("needs --master HOST:PORT"),
            std::string::npos);
  // Port 0 is taken only where our launcher waits for rank 0's port file.
  EXPECT_EQ(test::error_of([&] {
              resolve_dist_settings(plain, {{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "0"}}, {});
            }),
            "MASTER_PORT: 0 is outside the allowed range [1, 65535]");
  s = resolve_dist_settings(
      plain, {{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "0"}, {"EFFORT_STORE_PORT_FILE", "/tmp/p"}}, {});
  EXPECT_EQ(s.master_port, 0);
  EXPECT_EQ(s.store_port_file, "/tmp/p");
  Config bad = Config::load(exp());
  bad.apply_override("distributed.store=udp");
  EXPECT_THROW(validate_experiment(bad), Error);
}

}  // namespace
}  // namespace effort
