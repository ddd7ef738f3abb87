// Checkpoints one can trust: the real two-stage model resumes bit-identically on 1 process and on
// 2 ranks; a truncated or corrupted file is named and `--resume auto` falls back to the newest
// complete checkpoint; weights of another architecture are refused with the parameter named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <torch/torch.h>

#include "framework/core/error.h"
#include "framework/motion/npy.h"
#include "framework/run/checkpoint_files.h"
#include "framework/run/checkpoint_store.h"
#include "framework/train/trainer.h"
#include "tests/test_support.h"
#include "tests/torch/saved_weights.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

using test::run_cli;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const std::string& data_dir() { return test::prepared_sample_data(); }

/// The quickstart model made tiny; dropout stays on, so resuming must restore the random draws too.
std::string train_args(const std::string& run, long vae_steps, long denoiser_steps, const std::string& extra = "") {
  return "train " + std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml data.root=" + data_dir() +
         " denoiser.dim=32 text.dim=16 train.crop_frames=48 train.vae.batch_size=4 train.denoiser.batch_size=4"
         " train.vae.checkpoint_every=5 train.denoiser.checkpoint_every=5 train.vae.val_every=5 "
         "train.denoiser.val_every=5 train.threads=1"
         " train.vae.steps=" +
         std::to_string(vae_steps) + " train.denoiser.steps=" + std::to_string(denoiser_steps) + extra + " --run-dir " +
         run;
}

void expect_resume_is_bit_identical(const std::string& ranks) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli(train_args(d / "straight", 10, 10) + ranks, &out), 0) << out;
  // Interrupted twice: inside the VAE stage and inside the denoiser stage.
  ASSERT_EQ(run_cli(train_args(d / "resumed", 5, 10) + " --stage vae" + ranks, &out), 0) << out;
  ASSERT_EQ(run_cli(train_args(d / "resumed", 10, 5) + ranks, &out), 0) << out;
  EXPECT_TRUE(contains(out, "vae: resumed from")) << out;
  ASSERT_EQ(run_cli(train_args(d / "resumed", 10, 10) + ranks, &out), 0) << out;
  EXPECT_TRUE(contains(out, "denoiser: resumed from")) << out;
  EXPECT_TRUE(
      test::identical_weights(d / "straight/vae/ckpt-00000010/model.pt", d / "resumed/vae/ckpt-00000010/model.pt"));
  EXPECT_TRUE(test::identical_weights(d / "straight/denoiser/ckpt-00000010/model.pt",
                                      d / "resumed/denoiser/ckpt-00000010/model.pt"));
  EXPECT_EQ(read_file(d / "straight/latent.yaml"), read_file(d / "resumed/latent.yaml"));
}

TEST(Checkpoints, TheTwoStageModelResumesBitIdenticallyOnOneProcess) { expect_resume_is_bit_identical(""); }

TEST(Checkpoints, TheTwoStageModelResumesBitIdenticallyOnTwoRanks) { expect_resume_is_bit_identical(" --nproc 2"); }

TEST(Checkpoints, ATruncatedOrCorruptedFileIsNamedAndResumeFallsBack) {
  test::TempDir d;
  std::string out;
  std::string run = d / "run";
  ASSERT_EQ(run_cli(train_args(run, 10, 10), &out), 0) << out;
  const std::string newest = run + "/denoiser/ckpt-00000010", older = run + "/denoiser/ckpt-00000005";
  // Truncated: the file is shorter than what was written.
  fs::resize_file(newest + "/model.pt", fs::file_size(newest + "/model.pt") / 2);
  ASSERT_EQ(run_cli(train_args(run, 10, 12), &out), 0) << out;
  EXPECT_TRUE(contains(out, "checkpoint " + newest + " is unusable (" + newest + "/model.pt: ")) << out;
  EXPECT_TRUE(contains(out, "(truncated or replaced)); falling back to the next older one")) << out;
  EXPECT_TRUE(contains(out, "denoiser: resumed from " + older + " at step 5")) << out;
  // Corrupted in place: same size, one byte changed.
  const std::string latest = run + "/denoiser/ckpt-00000012";
  {
    std::fstream f(latest + "/optimizer.pt", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    char c = 0;
    f.read(&c, 1);
    f.seekp(200);
    c = static_cast<char>(c ^ 0x5a);
    f.write(&c, 1);
  }
  EXPECT_EQ(CheckpointStore::check(latest),
            latest + "/optimizer.pt: contents differ from what was written (corrupted)");
  // The resumed run rewrote ckpt-10 and kept the last two.
  EXPECT_EQ(CheckpointStore::newest_complete(run + "/denoiser"), newest);
  // Sampling from a damaged best checkpoint names the file.
  fs::resize_file(run + "/denoiser/best/model.pt", 100);
  EXPECT_EQ(run_cli("sample --run " + run + " --prompt \"a person walks\" --frames 24 --steps 2 --out " + (d / "m.npy"),
                    &out),
            1);
  EXPECT_TRUE(contains(out, run + "/denoiser/best/model.pt: 100 bytes, ")) << out;
}

// state.yaml damaged, missing, or without its files block (sizes and digests): each is named and
// resume falls back to the next older checkpoint.
TEST(Checkpoints, ADamagedOrIncompleteStateFileIsNamedAndResumeFallsBack) {
  test::TempDir d;
  std::string out;
  const std::string run = d / "run";
  ASSERT_EQ(run_cli(train_args(run, 5, 15) + " train.denoiser.keep_last=3", &out), 0) << out;
  const std::string c5 = run + "/denoiser/ckpt-00000005", c10 = run + "/denoiser/ckpt-00000010",
                    c15 = run + "/denoiser/ckpt-00000015";
  // No files block: it used to be trusted on LibTorch's checks alone.
  std::string state = read_file(c15 + "/state.yaml");
  state = state.substr(0, state.find("files:"));
  test::write_text(c15 + "/state.yaml", state);
  EXPECT_EQ(CheckpointStore::check(c15),
            c15 + "/state.yaml: no files block (the sizes and digests of model.pt and optimizer.pt)");
  // Not YAML at all, and missing.
  test::write_text(c10 + "/state.yaml", "step: [unclosed\n");
  EXPECT_TRUE(contains(CheckpointStore::check(c10), c10 + "/state.yaml: ")) << CheckpointStore::check(c10);
  ASSERT_EQ(run_cli(train_args(run, 5, 16) + " train.denoiser.keep_last=3", &out), 0) << out;
  EXPECT_TRUE(contains(out, "checkpoint " + c15 + " is unusable (" + c15 + "/state.yaml: no files block")) << out;
  EXPECT_TRUE(contains(out, "checkpoint " + c10 + " is unusable (" + c10 + "/state.yaml: ")) << out;
  EXPECT_TRUE(contains(out, "denoiser: resumed from " + c5 + " at step 5")) << out;
  fs::remove(run + "/denoiser/ckpt-00000016/state.yaml");
  EXPECT_TRUE(contains(CheckpointStore::check(run + "/denoiser/ckpt-00000016"), "state.yaml"))
      << CheckpointStore::check(run + "/denoiser/ckpt-00000016");
}

TEST(Checkpoints, WeightsOfAnotherArchitectureAreRefusedNamingTheParameter) {
  test::TempDir d;
  std::string out;
  std::string run = d / "run";
  ASSERT_EQ(run_cli(train_args(run, 5, 5), &out), 0) << out;
  // The same run folder with a wider denoiser: its checkpoint must not be taken.
  EXPECT_EQ(run_cli(train_args(run, 5, 10, " denoiser.dim=48") + " --stage denoiser", &out), 1);
  EXPECT_TRUE(contains(out, "ckpt-00000005/model.pt: parameter '")) << out;
  EXPECT_TRUE(contains(out, "in the file but [")) << out;
  EXPECT_TRUE(contains(out, "the weights are of another architecture")) << out;

  // In process: a missing parameter, a different shape and an extra one are each named.
  struct A : torch::nn::Module {
    explicit A(int out, bool extra) {
      lin = register_module("lin", torch::nn::Linear(4, out));
      if (extra) register_parameter("gain", torch::ones({1}));
    }
    torch::nn::Linear lin{nullptr};
  };
  auto bytes_of = [](torch::nn::Module& m) {
    torch::serialize::OutputArchive o;
    m.save(o);
    std::ostringstream os;
    o.save_to(os);
    return os.str();
  };
  A a(2, false), wider(3, false), extra(2, true);
  std::string saved = bytes_of(a);
  const torch::Tensor wider_before = wider.lin->weight.clone(), extra_before = extra.lin->weight.clone();
  EXPECT_EQ(test::error_of([&] { load_module_checked(wider, saved, "a.pt"); }),
            "a.pt: parameter 'lin.weight' has shape [2, 4] in the file but [3, 4] in this model: the weights are of "
            "another architecture");
  EXPECT_EQ(test::error_of([&] { load_module_checked(extra, saved, "a.pt"); }),
            "a.pt: parameter 'gain' is missing: the weights are of another architecture");
  EXPECT_EQ(test::error_of([&] { load_module_checked(a, bytes_of(extra), "b.pt"); }),
            "b.pt: the file has 'gain', which this model lacks: the weights are of another architecture");
  EXPECT_TRUE(contains(test::error_of([&] { load_module_checked(a, "not a zip", "c.pt"); }),
                       "c.pt: not a readable weights file"));
  // A refused file leaves the module as it was (extra's lin would have fitted); an accepted one
  // is copied in whole.
  EXPECT_TRUE(torch::equal(wider.lin->weight, wider_before));
  EXPECT_TRUE(torch::equal(extra.lin->weight, extra_before));
  A copy(2, false);
  load_module_checked(copy, saved, "a.pt");
  EXPECT_TRUE(torch::equal(copy.lin->weight, a.lin->weight));
  EXPECT_TRUE(torch::equal(copy.lin->bias, a.lin->bias));
}

}  // namespace
}  // namespace effort
