// Benchmarks, measured side by side in one run:
//  1. one denoiser training step (forward + backward + AdamW) in C++ vs the same architecture in
//     PyTorch eager (bench/denoiser_step.py, Debian's python3-torch), same sizes, batch, threads;
//  2. sampling latency of one motion with 50 DDIM steps and guidance, and the achieved GFLOP/s
//     against this machine's measured float32 matmul peak.
// Usage: train_step_bench EXP.yaml [batch] [frames] [threads] [steps] [rounds]
// EFFORT_PROFILE=trace.json also writes a chrome://tracing profile of three C++ steps.
#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "bench/bench_results.h"
#include "framework/core/config.h"
#include "framework/core/malloc_tuning.h"
#include "framework/core/phase_timer.h"
#include "framework/core/schema.h"
#include "framework/diffusion/ddim_sampler.h"
#include "framework/model/batched_matmul.h"
#include "framework/model/denoiser.h"
#include "framework/model/tensor_block_cache.h"

using namespace effort;

namespace {

/// Median wall time of `reps` calls, after one warm-up call.
double median_seconds(int reps, const std::function<void()>& fn) {
  fn();
  std::vector<double> v;
  for (int i = 0; i < reps; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    fn();
    v.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Analytic multiply-add count (x2 = FLOPs) of one denoiser forward pass.
double denoiser_flops(int64_t b, int64_t tp, int64_t g, int64_t d, int64_t layers, int64_t ff, int64_t text_len,
                      int64_t text_dim, int64_t c) {
  double n = static_cast<double>(b * tp * g);
  double proj = 4.0 * n * d * d;  // q, k, v, o of a self-attention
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
  keep_tensor_memory_in_process();
  install_tensor_block_cache();
  if (argc < 2) {
    std::fprintf(stderr, "usage: train_step_bench EXP.yaml [batch] [frames] [threads] [steps] [rounds]\n");
    return 2;
  }
  Config cfg = Config::load(argv[1]);
  validate_experiment(cfg);
  const int batch = argc > 2 ? std::atoi(argv[2]) : 16, frames = argc > 3 ? std::atoi(argv[3]) : 120;
  const int threads = argc > 4 ? std::atoi(argv[4]) : 2, steps = argc > 5 ? std::atoi(argv[5]) : 5;
  const int rounds = argc > 6 ? std::atoi(argv[6]) : 3;
  if (batch < 1 || frames < 8 || threads < 1 || steps < 1 || rounds < 1) {
    std::fprintf(stderr, "train_step_bench: batch, threads, steps and rounds must be >= 1 and frames >= 8\n");
    return 2;
  }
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
  std::vector<double> adamw;  // the optimiser's own share, timed inside each full step
  auto train_step = [&] {
    opt.zero_grad();
    model(z, t, cond).pow(2).mean().backward();
    auto t0 = std::chrono::steady_clock::now();
    opt.step();
    adamw.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  };
  auto forward_backward = [&] {
    opt.zero_grad();
    model(z, t, cond).pow(2).mean().backward();
  };
  if (const char* trace = std::getenv("EFFORT_PROFILE")) {
    // A chrome://tracing file of a few C++ steps, to see which ops the time goes to.
    torch::autograd::profiler::RecordProfile rp(trace);
    for (int i = 0; i < 3; ++i) train_step();
  }
  char cmd[512];
  std::snprintf(cmd, sizeof cmd, "/usr/bin/python3 %s/bench/denoiser_step.py %ld %ld %ld %d %d %d %d",
                EFFORT_SOURCE_DIR, static_cast<long>(d), static_cast<long>(heads), static_cast<long>(layers), batch,
                frames, threads, steps);
  // The machine is shared: C++ and Python alternate for `rounds` rounds, each side reports the
  // median step of a round, and the fastest round of each side is compared.
  std::printf(
      "denoiser train step (D=%ld, L=%ld, heads %ld, batch %d, %d frames, %d threads), median of %d steps per round:\n",
      static_cast<long>(d), static_cast<long>(layers), static_cast<long>(heads), batch, frames, threads, steps);
  // PyTorch runs twice per round: as installed, and with glibc told (by environment) to keep freed
  // memory the way keep_tensor_memory_in_process() tells it in the C++ binary, so the ratio that
  // is left is the code's, not the allocator's.
  const std::string tuned =
      "MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=1073741824 MALLOC_TOP_PAD_=268435456 ";
  auto python = [&](const std::string& env, double* full, double* fb) {
    *full = *fb = -1;
    if (std::getenv("EFFORT_BENCH_SKIP_PYTHON")) return;  // times the C++ side alone (profiling runs)
    if (FILE* f = popen((env + cmd).c_str(), "r")) {
      char line[256];
      while (fgets(line, sizeof line, f))
        if (std::sscanf(line, "python denoiser: %lf s/step, forward+backward %lf", full, fb) == 2) break;
      pclose(f);
    }
  };
  double cpp_aten = 1e30;  // the same step with attention's products through ATen's bmm
  double cpp = 1e30, cpp_fb = 1e30, cpp_nc = 1e30, py = 1e30, py_fb = 1e30, pyt = 1e30, pyt_fb = 1e30;
  auto aten_step = [&] {
    set_batched_matmul_enabled(false);
    const double t = median_seconds(steps, train_step);
    set_batched_matmul_enabled(true);
    return t;
  };
  for (int r = 0; r < rounds; ++r) {
    const double ca_first = r % 2 ? 0.0 : aten_step();
    // The C++ step also runs once per round with the tensor block cache off (malloc only).
    set_tensor_block_cache_enabled(false);
    double cn = median_seconds(steps, train_step);
    release_free_heap_memory();  // or the heap keeps the blocks the cache is about to hold again
    set_tensor_block_cache_enabled(true);
    const TensorBlockCacheStats s0 = tensor_block_cache_stats();
    double c = median_seconds(steps, train_step);
    const TensorBlockCacheStats s1 = tensor_block_cache_stats();
    double cf = median_seconds(steps, forward_backward), p, pf, pt, ptf;
    // ATen's bmm for attention's products: timed before the rest of the round in odd rounds and
    // after it in even ones, so neither side always runs on a warmer machine.
    double ca = r % 2 ? aten_step() : ca_first;
    cpp_aten = std::min(cpp_aten, ca);
    std::printf("  round %d: block cache %ld hits, %ld misses over %d full steps\n", r + 1,
                static_cast<long>(s1.hits - s0.hits), static_cast<long>(s1.misses - s0.misses), steps + 1);
    python("", &p, &pf);
    python(tuned, &pt, &ptf);
    std::printf(
        "  round %d: C++ %.4f s (fwd+bwd %.4f; %.4f s without the block cache, %.4f s with ATen's bmm), PyTorch %.4f s "
        "(fwd+bwd %.4f), PyTorch with the same malloc settings %.4f s (fwd+bwd %.4f)\n",
        r + 1, c, cf, cn, ca, p, pf, pt, ptf);
    std::fflush(stdout);
    // Each side's forward+backward comes from the round of its fastest full step, so that the
    // optimiser's share (their difference) is of one round and never negative from mixing two.
    if (c < cpp) cpp = c, cpp_fb = std::min(cf, c);
    cpp_nc = std::min(cpp_nc, cn);
    if (p > 0 && p < py) py = p, py_fb = std::min(pf, p);
    if (pt > 0 && pt < pyt) pyt = pt, pyt_fb = std::min(ptf, pt);
  }
  const bool have_py = py < 1e29 && pyt < 1e29;
  std::printf("  fastest round of each:\n");
  std::sort(adamw.begin(), adamw.end());
  std::printf(
      "  C++                  %.4f s/step (forward+backward %.4f s, AdamW %.4f s; timed inside the step: median %.4f "
      "s)\n",
      cpp, cpp_fb, cpp - cpp_fb, adamw[adamw.size() / 2]);
  const TensorBlockCacheStats cs = tensor_block_cache_stats();
  std::printf("  C++ without the block cache %.4f s/step (cache: %ld hits, %ld misses, %.0f MB held)\n", cpp_nc,
              static_cast<long>(cs.hits), static_cast<long>(cs.misses), (cs.cached_bytes + cs.live_bytes) / 1e6);
  if (have_py) {
    std::printf("  PyTorch              %.4f s/step (forward+backward %.4f s, AdamW %.4f s)\n", py, py_fb, py - py_fb);
    std::printf("  PyTorch, same malloc %.4f s/step (forward+backward %.4f s, AdamW %.4f s)\n", pyt, pyt_fb,
                pyt - pyt_fb);
  }
  std::printf("  C++ with attention's products by ATen's bmm %.4f s/step (before batched_matmul)\n", cpp_aten);
  std::printf(
      "  ratio C++/PyTorch = %.2f, C++/PyTorch with the same malloc settings = %.2f (goal <= 0.80 at the "
      "small size, <= 0.70 at the paper size)\n",
      have_py ? cpp / py : -1.0, have_py ? cpp / pyt : -1.0);

  // Where the C++ step's time goes, each figure timed directly (the phases of the step, and each
  // kind of sub-layer's forward and backward summed over the blocks), over `steps` more steps.
  {
    auto profiled_step = [&] {
      phases::Scope whole("step");
      {
        phases::Scope p("step: zero_grad");
        opt.zero_grad();
      }
      torch::Tensor loss;
      {
        phases::Scope p("step: forward (model and loss)");
        loss = model(z, t, cond).pow(2).mean();
      }
      {
        phases::Scope p("step: backward");
        loss.backward();
      }
      phases::Scope p("step: optimiser (AdamW)");
      opt.step();
    };
    // Before and after: the attention products through ATen's bmm, then through batched_matmul.
    for (bool ours : {false, true}) {
      set_batched_matmul_enabled(ours);
      const char* products = ours ? "batched_matmul" : "ATen bmm";
      profiled_step();  // warm-up
      phases::reset();
      phases::enable(true);
      for (int i = 0; i < steps; ++i) profiled_step();
      phases::enable(false);
      double whole = 0;
      for (const auto& p : phases::totals())
        if (p.name == "step") whole = p.seconds;
      std::printf(
          "  profile of %d C++ steps, attention products by %s (%.4f s/step): phase, s/step, share of the step\n",
          steps, products, whole / steps);
      for (const auto& p : phases::totals()) {
        std::printf("    %-46s %8.4f %5.1f %%\n", p.name.c_str(), p.seconds / steps, 100 * p.seconds / whole);
        bench::record("train_step_bench", "train step phase", p.seconds / steps, "s/step",
                      {{"experiment", argv[1]},
                       {"phase", p.name},
                       {"attention_products", products},
                       {"batch", batch},
                       {"frames", frames},
                       {"threads", threads},
                       {"steps", steps}});
      }
    }
    set_batched_matmul_enabled(true);
  }

  // Sampling: 196 frames, 50 DDIM steps, guidance (2 rows per motion per step), one motion and a
  // batch of 16 (a server's full batch): the share of the matmul peak each reaches, and what the
  // batch gives per request.
  model->eval();
  torch::NoGradGuard ng;
  const int64_t sf = 196, stp = sf / 4;
  auto a = torch::randn({1024, 1024}), bm = torch::randn({1024, 1024});
  double mm = median_seconds(20, [&] { torch::matmul(a, bm); });
  double peak = 2.0 * 1024 * 1024 * 1024 / mm / 1e9;
  NoiseSchedule sched;
  DdimOptions o;
  o.steps = 50;
  o.guidance = 7.5;
  const int sample_batches[] = {1, 16};
  double per_motion[2] = {0, 0}, share[2] = {0, 0}, sample_s[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const int64_t nb = sample_batches[k];
    Conditions sc;
    sc.effort = torch::ones({2 * nb, g, 2});
    sc.frame_pad = torch::zeros({2 * nb, stp}, torch::kBool);
    sc.text = torch::randn({2 * nb, text_len, text_dim});
    sc.text_pad = torch::zeros({2 * nb, text_len}, torch::kBool);
    VelocityModel vm = [&](const torch::Tensor& zz, const torch::Tensor& tt, const std::vector<Branch>&) {
      return model(zz, tt, sc);
    };
    sample_s[k] = median_seconds(1, [&] { ddim_sample(sched, vm, torch::randn({nb, stp, g, c}), o); });
    const double flops = 50 * denoiser_flops(2 * nb, stp, g, d, layers, ff, text_len, text_dim, c);
    per_motion[k] = sample_s[k] / static_cast<double>(nb);
    share[k] = flops / sample_s[k] / 1e9 / peak;
    std::printf(
        "sampling %ld x 196 frames, 50 DDIM steps with guidance: %.3f s (%.3f s per motion), %.1f GFLOP/s = %.0f%% of "
        "matmul peak %.1f GFLOP/s (goal >= %d %%)\n",
        static_cast<long>(nb), sample_s[k], per_motion[k], flops / sample_s[k] / 1e9, 100 * share[k], peak,
        nb == 1 ? 45 : 60);
  }
  std::printf("a batch of 16 gives x%.2f the per-request throughput of one motion alone (goal >= 2)\n",
              per_motion[0] / per_motion[1]);
  std::printf("OPENBLAS_CORETYPE=%s\n",
              std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "(unset)");
  const Json params = {{"experiment", argv[1]}, {"batch", batch}, {"frames", frames},
                       {"threads", threads},    {"steps", steps}, {"rounds", rounds}};
  bench::record("train_step_bench", "train step C++", cpp, "s", params);
  bench::record("train_step_bench", "train step C++, attention products by ATen's bmm", cpp_aten, "s", params);
  if (have_py) {
    bench::record("train_step_bench", "train step PyTorch eager", py, "s", params);
    bench::record("train_step_bench", "train step C++ / PyTorch eager", cpp / py, "ratio", params);
    bench::record("train_step_bench", "train step C++ / PyTorch eager, same malloc", cpp / pyt, "ratio", params);
  }
  // Sampling has its own settings: 196 frames, 50 DDIM steps, guidance (2 rows per motion).
  for (int k = 0; k < 2; ++k) {
    const Json sampling = {
        {"experiment", argv[1]},        {"frames", 196},     {"ddim_steps", 50}, {"batch", 2 * sample_batches[k]},
        {"motions", sample_batches[k]}, {"threads", threads}};
    bench::record("train_step_bench", "sampling 196 frames, 50 DDIM steps", sample_s[k], "s", sampling);
    bench::record("train_step_bench", "sampling share of matmul peak", share[k], "ratio", sampling);
  }
  bench::record("train_step_bench", "sampling per-request throughput, 16 motions / 1", per_motion[0] / per_motion[1],
                "ratio", {{"experiment", argv[1]}, {"frames", 196}, {"ddim_steps", 50}, {"threads", threads}});
  bench::record("train_step_bench", "matmul peak", peak, "GFLOP/s", {{"matrix", 1024}, {"threads", threads}});
  return 0;
}
