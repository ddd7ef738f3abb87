// Benchmarks, measured side by side in one run:
//  1. one denoiser training step (forward + backward + AdamW) in C++ vs the same architecture in
//     PyTorch eager (bench/denoiser_step.py, Debian's python3-torch), same sizes, batch, threads;
//  2. sampling latency of one motion with 50 DDIM steps and guidance, and the achieved GFLOP/s
//     against this machine's measured float32 matmul peak.
// Usage: train_step_bench EXP.yaml [batch] [frames] [threads] [steps]
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/model/denoiser.h"

using namespace effort;

namespace {

double seconds_per_call(int reps, const std::function<void()>& fn) {
  fn();
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < reps; ++i) fn();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
}

/// Analytic multiply-add count (x2 = FLOPs) of one denoiser forward pass.
double denoiser_flops(int64_t b, int64_t tp, int64_t g, int64_t d, int64_t layers, int64_t ff, int64_t text_len, int64_t text_dim, int64_t c) {
  double n = static_cast<double>(b * tp * g);
  double proj = 4.0 * n * d * d;                   // q, k, v, o of a self-attention
  double temporal = proj + 2.0 * b * g * tp * tp * d;
  double skeletal = proj + 2.0 * b * tp * g * g * d;
  double ema = 2.0 * n * d * d + 2.0 * n * g * d + 2.0 * b * g * (2 * d + 2 * d * d);
  double text = 2.0 * n * d * d + 2.0 * b * text_len * text_dim * d + 2.0 * n * text_len * d;
  double ffn = 2.0 * n * d * ff * d;
  double block = 2.0 * (temporal + skeletal + ema + text + ffn) + 5 * 2.0 * n * d;
  double io = 2.0 * n * (c * d + d * d) + 2.0 * n * (d * d + d * c);
  return layers * block + (layers / 2) * 2.0 * n * 2 * d * d + io;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: train_step_bench EXP.yaml [batch] [frames] [threads] [steps]\n");
    return 2;
  }
  Config cfg = Config::load(argv[1]);
  validate_experiment(cfg);
  const int batch = argc > 2 ? std::atoi(argv[2]) : 16, frames = argc > 3 ? std::atoi(argv[3]) : 120;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2, steps = argc > 5 ? std::atoi(argv[5]) : 5;
  torch::set_num_threads(threads);
  const int64_t text_len = 8, text_dim = 128, g = 7, c = 32;
  cfg.set("denoiser.text_dim", YAML::Node(text_dim), Source{"bench"});
  Denoiser model(cfg);
  const int64_t d = cfg.at("denoiser.dim").as<int64_t>(), layers = cfg.at("denoiser.layers").as<int64_t>();
  const int64_t heads = cfg.at("denoiser.heads").as<int64_t>(), ff = cfg.at("denoiser.ff_mult").as<int64_t>();
  torch::optim::AdamW opt(model->parameters(), torch::optim::AdamWOptions(1e-3));
  const int64_t tp = frames / 4;
  auto z = torch::randn({batch, tp, g, c});
  Conditions cond;
  cond.effort = torch::ones({batch, g, 2});
  cond.frame_pad = torch::zeros({batch, tp}, torch::kBool);
  cond.text = torch::randn({batch, text_len, text_dim});
  cond.text_pad = torch::zeros({batch, text_len}, torch::kBool);
  auto t = torch::randint(0, 1000, {batch}, torch::kLong);
  model->train();
  double cpp = seconds_per_call(steps, [&] {
    opt.zero_grad();
    model(z, t, cond).pow(2).mean().backward();
    opt.step();
  });
  char cmd[512];
  std::snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/bench/denoiser_step.py %ld %ld %ld %d %d %d %d", EFFORT_SOURCE_DIR,
                static_cast<long>(d), static_cast<long>(heads), static_cast<long>(layers), batch, frames, threads, steps);
  double py = -1;
  if (FILE* p = popen(cmd, "r")) {
    char line[256];
    while (fgets(line, sizeof line, p))
      if (std::sscanf(line, "python denoiser: %lf", &py) == 1) break;
    pclose(p);
  }
  std::printf("denoiser train step (D=%ld, L=%ld, heads %ld, batch %d, %d frames, %d threads):\n", static_cast<long>(d),
              static_cast<long>(layers), static_cast<long>(heads), batch, frames, threads);
  std::printf("  C++      %.4f s/step\n  PyTorch  %.4f s/step\n  ratio C++/PyTorch = %.2f (target <= 0.80)\n", cpp, py, py > 0 ? cpp / py : -1.0);

  // Sampling: 196 frames, 50 DDIM steps, guidance (batch 2 per step).
  model->eval();
  torch::NoGradGuard ng;
  const int64_t sf = 196, stp = sf / 4;
  Conditions sc;
  sc.effort = torch::ones({2, g, 2});
  sc.frame_pad = torch::zeros({2, stp}, torch::kBool);
  sc.text = torch::randn({2, text_len, text_dim});
  sc.text_pad = torch::zeros({2, text_len}, torch::kBool);
  NoiseSchedule sched;
  VelocityModel vm = [&](const torch::Tensor& zz, const torch::Tensor& tt, const torch::Tensor&) { return model(zz, tt, sc); };
  DdimOptions o;
  o.steps = 50;
  o.guidance = 7.5;
  double sample_s = seconds_per_call(1, [&] { ddim_sample(sched, vm, torch::randn({1, stp, g, c}), o); });
  double flops = 50 * denoiser_flops(2, stp, g, d, layers, ff, text_len, text_dim, c);
  auto a = torch::randn({1024, 1024}), bm = torch::randn({1024, 1024});
  double mm = seconds_per_call(20, [&] { torch::matmul(a, bm); });
  double peak = 2.0 * 1024 * 1024 * 1024 / mm / 1e9;
  std::printf("sampling 196 frames, 50 DDIM steps with guidance: %.3f s, %.1f GFLOP/s = %.0f%% of matmul peak %.1f GFLOP/s\n",
              sample_s, flops / sample_s / 1e9, 100 * flops / sample_s / 1e9 / peak, peak);
  std::printf("OPENBLAS_CORETYPE=%s\n", std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "(unset)");
  return 0;
}
