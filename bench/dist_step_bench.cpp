// Data-parallel training speed, measured side by side in one run: training samples/s of the real
// denoiser (random latents and text states, the experiment's global batch and crop length) on
// 1 process x 2 threads and on 2 ranks x 1 thread over Gloo, the share of each step spent blocked
// on the gradient all-reduce, and the cost of one all-reduce of every gradient on its own.
// Both sides run through the project's one training loop (Trainer) in child processes, the ranks
// started by the project's launcher; rounds alternate the two sides, the best round of each counts.
// Usage: dist_step_bench [--steps N] [--rounds R] EXP.yaml [EXP.yaml ...]
#include <torch/torch.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include "bench/bench_results.h"
#include "framework/core/config.h"
#include "framework/core/json.h"
#include "framework/core/log.h"
#include "framework/core/malloc_tuning.h"
#include "framework/core/schema.h"
#include "framework/core/seeding.h"
#include "framework/core/subprocess.h"
#include "framework/distributed/dist_settings.h"
#include "framework/distributed/launcher.h"
#include "framework/distributed/process_group.h"
#include "framework/model/denoiser.h"
#include "framework/model/tensor_block_cache.h"
#include "framework/motion/npy.h"
#include "framework/train/motion_batcher.h"
#include "framework/train/trainer.h"

using namespace effort;
namespace fs = std::filesystem;

namespace {

constexpr int64_t kTextLen = 8, kTextDim = 128, kGroups = 7, kChannels = 32;

/// One side of the comparison: trains `steps` denoiser steps into `dir` through the Trainer.
int worker(const std::string& exp, const std::string& dir, int steps) {
  Config cfg = Config::load(exp);
  validate_experiment(cfg);
  cfg.set("denoiser.text_dim", YAML::Node(kTextDim), Source{"bench"});
  const int batch = static_cast<int>(cfg.at("train.denoiser.batch_size").as<long>());
  const int64_t tp = cfg.at("train.crop_frames").as<long>() / 4;
  torch::set_num_threads(std::atoi(std::getenv("EFFORT_TORCH_THREADS") ? std::getenv("EFFORT_TORCH_THREADS") : "2"));
  DistSettings ds = resolve_dist_settings(cfg, environment(), {});
  std::unique_ptr<DistGroup> group;
  if (ds.distributed()) group = std::make_unique<DistGroup>(ds);
  TrainSync& sync = group ? static_cast<TrainSync&>(*group) : single_process();
  torch::manual_seed(1);
  Denoiser model(cfg);
  TrainSettings s = TrainSettings::from(ConfigNode(cfg, "train.denoiser"));
  s.steps = steps;
  s.log_every = 2;  // the first interval holds the warm-up and is left out
  s.val_every = s.checkpoint_every = 1000000;
  s.warmup = 0;
  Trainer trainer(dir, "bench", s, *model, sync);
  BatchPlan whole;
  whole.items.resize(static_cast<size_t>(batch));
  const std::pair<size_t, size_t> shard = whole.shard(sync.rank(), sync.world());
  const size_t b0 = shard.first, b1 = shard.second;
  trainer.run(
      [&](long step, std::map<std::string, double>&) {
        auto gen = at::detail::createCPUGenerator(mix_seed(1, static_cast<uint64_t>(step)));
        auto rows = [&](torch::Tensor t) { return t.slice(0, static_cast<int64_t>(b0), static_cast<int64_t>(b1)); };
        auto z = rows(torch::randn({batch, tp, kGroups, kChannels}, gen, torch::kFloat32));
        auto t = rows(torch::randint(0, 1000, {batch}, gen, torch::kLong));
        Conditions cond;
        cond.text = rows(torch::randn({batch, kTextLen, kTextDim}, gen, torch::kFloat32));
        cond.effort = torch::ones({z.size(0), kGroups, 2});
        cond.frame_pad = torch::zeros({z.size(0), tp}, torch::kBool);
        cond.text_pad = torch::zeros({z.size(0), kTextLen}, torch::kBool);
        return model(z, t, cond).pow(2).sum() / static_cast<double>(batch * tp * kGroups * kChannels);
      },
      [] { return 0.0; }, false);
  // One all-reduce of every gradient, nothing to overlap it with.
  if (group) {
    std::vector<torch::Tensor> params;
    for (auto& p : model->parameters()) params.push_back(p);
    auto grads = group->attach(params);
    size_t bytes = 0;
    for (auto& p : params) bytes += static_cast<size_t>(p.numel()) * sizeof(float);
    grads->finish();
    group->take_wait_seconds();
    std::vector<double> times;
    for (int i = 0; i < 5; ++i) {
      grads->finish();
      times.push_back(group->take_wait_seconds());
    }
    std::sort(times.begin(), times.end());
    if (sync.writer())
      write_file_atomic(dir + "/allreduce.txt", std::to_string(bytes) + " " + std::to_string(times[2]) + "\n");
    group->close();
  }
  return 0;
}

struct Side {
  double samples_per_s = 0, wait_share = 0, step_s = 0;
};

/// The best post-warm-up interval of a run's metrics.jsonl.
Side read_side(const std::string& dir, int batch) {
  std::istringstream in(read_file(dir + "/bench/metrics.jsonl"));
  std::string line;
  Side best;
  bool first = true;
  while (std::getline(in, line)) {
    if (first) {
      first = false;
      continue;
    }
    const Json j = parse_json(line, dir + "/bench/metrics.jsonl");
    auto num = [&](const char* key) {
      const double v = json_double(j, key);
      return std::isfinite(v) ? v : 0.0;
    };
    const double sps = num("samples_per_s");
    if (sps > best.samples_per_s) best = {sps, num("allreduce_wait_share"), batch / sps};
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  keep_tensor_memory_in_process();
  install_tensor_block_cache();
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // our lines stay in order with the children's
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 4 && args[0] == "--worker") return worker(args[1], args[2], std::atoi(args[3].c_str()));
  int steps = 8, rounds = 2;
  std::vector<std::string> exps;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--steps" && i + 1 < args.size())
      steps = std::atoi(args[++i].c_str());
    else if (args[i] == "--rounds" && i + 1 < args.size())
      rounds = std::atoi(args[++i].c_str());
    else
      exps.push_back(args[i]);
  }
  if (exps.empty() || steps < 4 || rounds < 1) {
    std::fprintf(stderr, "usage: dist_step_bench [--steps N>=4] [--rounds R>=1] EXP.yaml [EXP.yaml ...]\n");
    return 2;
  }
  const char* core = std::getenv("OPENBLAS_CORETYPE");
  std::printf("OPENBLAS_CORETYPE=%s; %d steps per side per round (the first 2 are warm-up), %d rounds\n",
              core ? core : "(unset)", steps, rounds);
  std::error_code ec;
  const std::string self = current_executable();
  for (const auto& exp : exps) {
    Config cfg = Config::load(exp);
    validate_experiment(cfg);
    const int batch = static_cast<int>(cfg.at("train.denoiser.batch_size").as<long>());
    std::printf("\n%s: denoiser D=%ld L=%ld, global batch %d, %ld frames\n", exp.c_str(),
                cfg.at("denoiser.dim").as<long>(), cfg.at("denoiser.layers").as<long>(), batch,
                cfg.at("train.crop_frames").as<long>());
    Side one, two;
    double ar_bytes = 0, ar_s = 1e30;
    for (int r = 0; r < rounds; ++r) {
      char tmpl[] = "/tmp/effort-dist-bench-XXXXXX";
      std::string dir = ::mkdtemp(tmpl);
      std::string cmd = "EFFORT_LOG_LEVEL=warn EFFORT_TORCH_THREADS=2 OMP_NUM_THREADS=2 " + self + " --worker " + exp +
                        " " + dir + "/one/bench " + std::to_string(steps) + " > " + dir + "/one.log 2>&1";
      fs::create_directories(dir + "/one");
      if (std::system(cmd.c_str()) != 0) {
        std::fprintf(stderr, "1-process side failed: see %s/one.log\n", dir.c_str());
        return 1;
      }
      LaunchPlan plan;
      plan.argv = {self, "--worker", exp, dir + "/two/bench", std::to_string(steps)};
      plan.settings.nproc = 2;
      plan.threads_per_rank = 1;
      plan.env["EFFORT_LOG_LEVEL"] = "warn";
      fs::create_directories(dir + "/two");
      log::set_level(log::Level::kWarn);
      if (launch_ranks(plan) != 0) {
        std::fprintf(stderr, "2-rank side failed\n");
        return 1;
      }
      Side a = read_side(dir + "/one", batch), b = read_side(dir + "/two", batch);
      std::istringstream ar(read_file(dir + "/two/bench/allreduce.txt"));
      double bytes = 0, secs = 0;
      ar >> bytes >> secs;
      std::printf(
          "  round %d: 1x2 %.2f samples/s | 2x1 %.2f samples/s, all-reduce wait %.1f%% of the step | one all-reduce of "
          "%.1f MB: %.1f ms\n",
          r + 1, a.samples_per_s, b.samples_per_s, 100 * b.wait_share, bytes / 1e6, secs * 1e3);
      if (a.samples_per_s > one.samples_per_s) one = a;
      if (b.samples_per_s > two.samples_per_s) two = b;
      ar_bytes = bytes;
      ar_s = std::min(ar_s, secs);
      fs::remove_all(dir, ec);
    }
    std::printf(
        "  best: 1 process x 2 threads %.2f samples/s (%.3f s/step) | 2 ranks x 1 thread %.2f samples/s (%.3f s/step): "
        "ratio %.2f\n",
        one.samples_per_s, one.step_s, two.samples_per_s, two.step_s, two.samples_per_s / one.samples_per_s);
    std::printf(
        "  all-reduce: %.1f%% of the 2-rank step spent blocked on it (goal < 10%%); alone, %.1f MB in %.1f ms = %.2f "
        "GB/s over loopback\n",
        100 * two.wait_share, ar_bytes / 1e6, ar_s * 1e3, ar_bytes / ar_s / 1e9);
    const Json params = {{"experiment", exp}, {"steps", steps}, {"rounds", rounds}};
    bench::record("dist_step_bench", "2 ranks x 1 thread / 1 process x 2 threads, samples/s",
                  two.samples_per_s / one.samples_per_s, "ratio", params);
    bench::record("dist_step_bench", "all-reduce wait share of the 2-rank step", two.wait_share, "ratio", params);
  }
  return 0;
}
