// The trainer: schedule, checkpoints kept and written atomically, and bit-identical resume.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "framework/core/error.h"
#include "framework/run/checkpoint_store.h"
#include "framework/train/trainer.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

struct Tiny : torch::nn::Module {
  Tiny() { lin = register_module("lin", torch::nn::Linear(4, 1)); }
  torch::nn::Linear lin{nullptr};
};

TrainSettings settings(long steps) {
  TrainSettings s;
  s.steps = steps;
  s.batch_size = 8;
  s.lr = 0.05;
  s.warmup = 3;
  s.decay_at = {6};
  s.checkpoint_every = 2;
  s.val_every = 2;
  s.log_every = 1;
  s.keep_last = 2;
  return s;
}

// Each step draws its data from torch's global RNG, so resume must restore that RNG too.
Trainer::StepFn regression(Tiny& m) {
  return [&m](long, std::map<std::string, double>&) {
    auto x = torch::randn({8, 4});
    auto y = x.sum(1, true);
    return (m.lin(x) - y).pow(2).mean();
  };
}

std::string tmpdir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("effort_trainer_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

TEST(Trainer, WarmupThenStepDecay) {
  TrainSettings s = settings(10);
  EXPECT_NEAR(s.lr_at(0), 0.05 / 3, 1e-12);
  EXPECT_NEAR(s.lr_at(2), 0.05, 1e-12);
  EXPECT_NEAR(s.lr_at(5), 0.05, 1e-12);
  EXPECT_NEAR(s.lr_at(6), 0.005, 1e-12);
}

TEST(Trainer, ResumeIsBitIdenticalToAnUninterruptedRun) {
  std::string a = tmpdir("a"), b = tmpdir("b");
  torch::manual_seed(5);
  Tiny straight;
  {
    Trainer t(a, "a", settings(10), straight);
    t.run(
        regression(straight), [] { return 1.0; }, false);
  }
  torch::manual_seed(5);
  Tiny first;
  {
    Trainer t(b, "b", settings(6), first);
    t.run(
        regression(first), [] { return 1.0; }, false);
  }
  torch::manual_seed(999);  // resume must not depend on the RNG state of the new process
  Tiny resumed;
  std::string extra_seen;
  {
    Trainer t(b, "b", settings(10), resumed);
    t.set_extra_state([] { return std::string("rng-of-the-batcher"); }, [&](const std::string& s) { extra_seen = s; });
    t.run(
        regression(resumed), [] { return 1.0; }, true);
    EXPECT_EQ(t.step(), 10);
  }
  EXPECT_TRUE(torch::equal(straight.lin->weight, resumed.lin->weight));
  EXPECT_TRUE(torch::equal(straight.lin->bias, resumed.lin->bias));
  EXPECT_EQ(extra_seen, "");  // the first run saved no extra state
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Trainer, KeepsTheLastCheckpointsAndTheBest) {
  std::string d = tmpdir("keep");
  Tiny m;
  std::vector<double> vals = {5, 3, 4, 6, 7};
  size_t k = 0;
  Trainer t(d, "keep", settings(10), m);
  t.run(
      regression(m), [&] { return vals[std::min(k++, vals.size() - 1)]; }, false);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"best", "ckpt-00000008", "ckpt-00000010", "metrics.jsonl"}));
  EXPECT_DOUBLE_EQ(t.best_val(), 3);
  // A half-written checkpoint from a crash is never picked up.
  fs::create_directories(d + "/ckpt-00000099.tmp");
  EXPECT_EQ(CheckpointStore::latest(d), d + "/ckpt-00000010");
  Tiny loaded;
  CheckpointStore::load_weights(d, loaded);
  EXPECT_THROW(CheckpointStore::load_weights(d + "/missing", loaded), Error);
  fs::remove_all(d);
}

TEST(Trainer, NonFiniteLossStopsWithAClearError) {
  std::string d = tmpdir("nan");
  Tiny m;
  Trainer t(d, "nan", settings(4), m);
  EXPECT_THROW(t.run(
                   [&](long, std::map<std::string, double>&) {
                     return m.lin(torch::randn({2, 4})).sum() * std::nan("");
                   },
                   [] { return 1.0; }, false),
               Error);
  fs::remove_all(d);
}

}  // namespace
}  // namespace effort
