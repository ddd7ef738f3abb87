// Crash consistency, shown by killing the process (SIGKILL, EFFORT_FAULT) where it hurts: a
// checkpoint killed before its rename or inside the best/ swap, a data prepare killed among its
// clips or before its statistics, a sweep killed while writing its record. After each, what is
// left is either the old state or the new one, never a mixture that is trusted.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "framework/core/file_io.h"
#include "framework/core/json.h"
#include "framework/run/checkpoint_store.h"
#include "framework/sweep/sweep_plan.h"
#include "tests/test_support.h"
#include "tests/torch/saved_weights.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

using test::run_cli;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// Runs the CLI with EFFORT_FAULT=`fault` in its environment; returns its exit status (-1 when
/// a signal ended it).
int run_cli_with_fault(const std::string& fault, const std::string& args, std::string* out) {
  ::setenv("EFFORT_FAULT", fault.c_str(), 1);
  const int rc = run_cli(args, out);
  ::unsetenv("EFFORT_FAULT");
  return rc;
}

std::string train_args(const std::string& run, const std::string& data, int steps = 10) {
  return "train " + std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml data.root=" + data +
         " denoiser.dim=32 text.dim=16 train.crop_frames=48 train.vae.batch_size=4 train.denoiser.batch_size=4"
         " train.vae.checkpoint_every=5 train.denoiser.checkpoint_every=5 train.vae.val_every=5"
         " train.denoiser.val_every=5 train.threads=1 train.vae.steps=" +
         std::to_string(steps) + " train.denoiser.steps=" + std::to_string(steps) + " --run-dir " + run;
}

/// The checkpoint a fake stage writes: model.pt and optimizer.pt holding `tag`.
void save_fake(const CheckpointStore& store, long step, bool best, const std::string& tag) {
  CheckpointState st;
  st.step = step;
  store.save(st, best, 2, [&](const std::string& dir) {
    write_file_atomic(dir + "/model.pt", "model " + tag);
    write_file_atomic(dir + "/optimizer.pt", "optimizer " + tag);
  });
}

/// Runs `body` in a forked child with EFFORT_FAULT=`fault`; returns whether SIGKILL ended it.
template <class F>
bool killed_in_child(const std::string& fault, F&& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setenv("EFFORT_FAULT", fault.c_str(), 1);
    body();
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

TEST(CrashConsistency, AKillInsideTheBestSwapLeavesACompleteBest) {
  test::TempDir d;
  const CheckpointStore store(d.path());
  save_fake(store, 1, true, "one");
  ASSERT_EQ(CheckpointStore::check(d / "best"), "");
  // Killed after the new best/ took the old one's place, before the old one was removed.
  EXPECT_TRUE(killed_in_child("checkpoint.best_swap", [&] { save_fake(store, 2, true, "two"); }));
  EXPECT_EQ(CheckpointStore::check(d / "best"), "");
  EXPECT_EQ(read_file(d / "best/model.pt"), "model two");
  EXPECT_EQ(read_file(d / "best.old/model.pt"), "model one");  // exchanged out, not yet removed
  // Killed before the rename: best/ is still the old one, whole.
  EXPECT_TRUE(killed_in_child("checkpoint.before_rename", [&] { save_fake(store, 3, true, "three"); }));
  EXPECT_EQ(CheckpointStore::check(d / "best"), "");
  EXPECT_EQ(read_file(d / "best/model.pt"), "model two");
  // The next save clears what the kills left and goes on.
  save_fake(store, 4, true, "four");
  EXPECT_EQ(read_file(d / "best/model.pt"), "model four");
  EXPECT_FALSE(fs::exists(d / "best.tmp"));
  EXPECT_FALSE(fs::exists(d / "best.old"));
  EXPECT_EQ(CheckpointStore::newest_complete(d.path()), d / "ckpt-00000004");
}

// Killed at the third checkpoint write (the VAE's step 10) and in the second best/ swap: the
// resumed run ends with exactly the weights of a run never interrupted.
TEST(CrashConsistency, TrainingKilledAtACheckpointResumesBitIdentically) {
  test::TempDir d;
  const std::string& data = test::prepared_sample_data();
  std::string out;
  ASSERT_EQ(run_cli(train_args(d / "straight", data), &out), 0) << out;
  for (const std::string fault : {"checkpoint.before_rename@3", "checkpoint.best_swap@2"}) {
    const std::string run = d / ("killed-" + fault.substr(11, fault.find('@') - 11));
    EXPECT_NE(run_cli_with_fault(fault, train_args(run, data), &out), 0) << fault << ": " << out;
    for (const char* stage : {"vae", "denoiser"}) {
      if (fs::exists(run + "/" + stage + "/best")) {
        EXPECT_EQ(CheckpointStore::check(run + "/" + stage + "/best"), "") << fault;
      }
    }
    ASSERT_EQ(run_cli(train_args(run, data), &out), 0) << fault << ": " << out;
    EXPECT_TRUE(test::identical_weights(d / "straight/denoiser/ckpt-00000010/model.pt",
                                        run + "/denoiser/ckpt-00000010/model.pt"))
        << fault;
    EXPECT_TRUE(test::identical_weights(d / "straight/denoiser/best/model.pt", run + "/denoiser/best/model.pt"))
        << fault;
  }
}

TEST(CrashConsistency, AHalfPreparedFolderIsRefusedUntilPrepareIsRunAgain) {
  test::TempDir d;
  std::string out;
  const std::string prepare = "data prepare --source " + test::samples() + " --out ";
  const std::string one_step = " --stage vae";
  for (const char* fault : {"prepare.mid_clips", "prepare.before_stats"}) {
    const std::string data = d / fault;
    EXPECT_NE(run_cli_with_fault(fault, prepare + data, &out), 0) << fault << ": " << out;
    EXPECT_TRUE(fs::exists(data + "/PREPARING")) << fault;
    EXPECT_NE(run_cli(train_args(d / "refused", data, 1) + one_step, &out), 0) << out;
    EXPECT_TRUE(contains(out, "was not completely prepared")) << out;
    EXPECT_TRUE(contains(out, "re-run `effort data prepare --out " + data)) << out;
    ASSERT_EQ(run_cli(prepare + data, &out), 0) << out;
    EXPECT_FALSE(fs::exists(data + "/PREPARING"));
  }
  // A re-prepare over a complete folder, killed before its statistics, is refused too: its new
  // clips would otherwise meet the old Mean/Std.
  const std::string data = d / "prepare.mid_clips";
  EXPECT_NE(run_cli_with_fault("prepare.before_stats", prepare + data, &out), 0) << out;
  EXPECT_NE(run_cli(train_args(d / "refused2", data, 1) + one_step, &out), 0) << out;
  EXPECT_TRUE(contains(out, "was not completely prepared")) << out;
  ASSERT_EQ(run_cli(prepare + data, &out), 0) << out;
  EXPECT_EQ(run_cli(train_args(d / "trained", data, 1) + one_step, &out), 0) << out;
}

TEST(CrashConsistency, ASweepKilledWritingItsRecordLeavesItValidAndOneSweepHoldsAFolder) {
  test::TempDir d;
  std::string out;
  const std::string sweep = d / "sweep.yaml";
  write_file_atomic(sweep,
                    "base: " + std::string(EFFORT_SOURCE_DIR) +
                        "/experiments/quickstart.yaml\nname: tiny\ndata: {root: " + test::prepared_sample_data() +
                        "}\ndenoiser: {dim: 32}\ntext: {dim: 16}\ntrain:\n  crop_frames: 48\n  threads: 1\n"
                        "  vae: {steps: 2, batch_size: 4}\n  denoiser: {steps: 2, batch_size: 4}\n"
                        "sweep:\n  mode: list\n  runs:\n    - {name: a, set: {seed: 1}}\n"
                        "    - {name: b, set: {seed: 2}}\n");
  const std::string runs = d / "runs";
  ASSERT_EQ(run_cli("sweep " + sweep + " --run-dir " + runs + " --only a", &out), 0) << out;
  // The next invocation's first record write is killed between its flush and its rename (before
  // any point starts): the record is the old one, whole.
  EXPECT_NE(run_cli_with_fault("sweep.record_write", "sweep " + sweep + " --run-dir " + runs, &out), 0) << out;
  const Json record = Json::parse(read_file(runs + "/sweep.json"), nullptr, false);
  ASSERT_FALSE(record.is_discarded()) << read_file(runs + "/sweep.json");
  ASSERT_EQ(record["points"].size(), 2u);
  EXPECT_EQ(record["points"][0]["status"], "finished");
  EXPECT_EQ(record["points"][1]["status"], "not run");
  {
    // While one sweep holds the folder, another is refused, naming the holder.
    const FileLock held = lock_sweep_folder(runs);
    EXPECT_NE(run_cli("sweep " + sweep + " --run-dir " + runs, &out), 0) << out;
    EXPECT_TRUE(contains(out, "is in use by another process (pid " + std::to_string(::getpid()) + ")")) << out;
  }
  // Released (as a killed sweep's lock is, by the kernel): the sweep runs and finishes.
  ASSERT_EQ(run_cli("sweep " + sweep + " --run-dir " + runs, &out), 0) << out;
  const Json done = Json::parse(read_file(runs + "/sweep.json"));
  EXPECT_EQ(done["points"][0]["status"], "already finished") << done.dump();
  EXPECT_EQ(done["points"][1]["status"], "finished") << done.dump();
}

}  // namespace
}  // namespace effort
