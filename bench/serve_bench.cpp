// Serving throughput and latency, measured side by side in one run: a real gRPC server on
// 127.0.0.1 (in this process) with dynamic batching on (max batch 16, 5 ms queue delay) and off
// (max batch 1), at 1, 4 and 16 concurrent clients, each client its own channel sending
// requests back to back. Prints requests/s, p50 and p99 latency, and the on/off ratio.
// Usage: serve_bench RUN_DIR [--steps 50] [--frames 120] [--rounds 1]
#include <grpcpp/grpcpp.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_main.h"
#include "bench/bench_results.h"
#include "effort/v1/motion.grpc.pb.h"
#include "framework/core/log.h"
#include "framework/sampling/run_sampler.h"
#include "services/motion_server.h"

using namespace effort;
using Clock = std::chrono::steady_clock;

namespace {

// The requests' prompts, over the wire and to the sampler alone.
const char* const kPrompts[] = {"a person waves both hands", "a person walks forward", "a person kicks",
                                "a person bows"};

struct Result {
  double rps = 0, p50 = 0, p99 = 0, mean_batch = 0;
  int failed = 0;
};

Result load(int port, int clients, int requests, int steps, int frames) {
  std::vector<double> lat;
  std::mutex mu;
  std::atomic<int> next{0}, failed{0};
  std::atomic<long> batch_sum{0};
  const auto t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&, c] {
      auto stub = v1::MotionService::NewStub(
          grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
      for (int i = next++; i < requests; i = next++) {
        v1::GenerateRequest r;
        r.set_prompt(kPrompts[i % 4]);
        r.set_frames(frames);
        r.set_steps(steps);
        r.set_seed(static_cast<uint64_t>(i));
        r.set_scale(0.7f + 0.1f * static_cast<float>(i % 7));
        grpc::ClientContext ctx;
        v1::GenerateResponse g;
        const auto s = Clock::now();
        grpc::Status st = stub->Generate(&ctx, r, &g);
        const double l = std::chrono::duration<double>(Clock::now() - s).count();
        if (!st.ok()) {
          ++failed;
          continue;
        }
        batch_sum += g.batch_size();
        std::lock_guard<std::mutex> lk(mu);
        lat.push_back(l);
      }
      (void)c;
    });
  for (auto& t : threads) t.join();
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  Result r;
  r.failed = failed;
  if (lat.empty()) return r;
  std::sort(lat.begin(), lat.end());
  r.rps = static_cast<double>(lat.size()) / wall;
  r.p50 = lat[lat.size() / 2];
  r.p99 = lat[std::min(lat.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(lat.size())))];
  r.mean_batch = static_cast<double>(batch_sum) / static_cast<double>(lat.size());
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, int> flags{{"steps", 50}, {"frames", 120}, {"rounds", 1}};
  if (!bench::start(argc, argv, "serve_bench RUN_DIR [--steps 50] [--frames 120] [--rounds 1]", flags)) return 2;
  const int steps = flags["steps"], frames = flags["frames"], rounds = flags["rounds"];
  torch::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  log::set_level(log::Level::kWarn);
  const char* core = std::getenv("OPENBLAS_CORETYPE");
  std::printf("serving %s: %d frames, %d DDIM steps, %d torch threads, OPENBLAS_CORETYPE=%s\n", argv[1], frames, steps,
              torch::get_num_threads(), core ? core : "(unset)");
  ServeOptions on, off;
  on.address = off.address = "127.0.0.1:0";
  on.host.max_batch = 16;
  on.host.max_queue_delay_ms = 5;
  off.host.max_batch = 1;
  on.host.max_inflight = off.host.max_inflight = 256;
  // What bounds batching: the sampler alone (no server, no wire), 16 requests in one batched pass
  // against one request, per request. Batching cannot gain more than this on these cores.
  {
    RunSampler sampler(argv[1]);
    std::vector<SampleRequest> qs;
    for (int i = 0; i < 16; ++i) {
      EffortRequest e;
      e.prompt = kPrompts[i % 4];
      e.frames = frames;
      e.steps = steps;
      e.seed = static_cast<uint64_t>(i);
      e.scale = 0.7 + 0.1 * (i % 7);
      qs.push_back(resolve_request(e, sampler.limits(), sampler.normaliser()));
    }
    sampler.generate(qs[0]);  // warm-up, of both shapes
    sampler.generate_batch(qs);
    auto time = [](const std::function<void()>& f) {
      const auto t0 = Clock::now();
      f();
      return std::chrono::duration<double>(Clock::now() - t0).count();
    };
    // Medians of 3, alternating.
    std::vector<double> alones, batches;
    for (int r = 0; r < 3; ++r) {
      alones.push_back(time([&] { sampler.generate(qs[static_cast<size_t>(1 + r)]); }));
      batches.push_back(time([&] { sampler.generate_batch(qs); }));
    }
    std::sort(alones.begin(), alones.end());
    std::sort(batches.begin(), batches.end());
    const double alone = alones[1], batch = batches[1];
    const double ceiling = alone / (batch / 16);
    std::printf(
        "the sampler alone (medians of 3): one request %.3f s, 16 in one batch %.3f s (%.3f s each): batching's "
        "ceiling on these cores x%.2f requests/s\n",
        alone, batch, batch / 16, ceiling);
    const Json params = {{"run", argv[1]}, {"steps", steps}, {"frames", frames}};
    bench::record("serve_bench", "sampler alone, per-request throughput 16 in a batch / 1", ceiling, "ratio", params);
  }
  MotionServer batching(argv[1], on), single(argv[1], off);
  std::printf("%8s | %-34s | %-34s | %s\n", "clients", "batching on: req/s  p50  p99 (batch)",
              "batching off: req/s  p50  p99", "on/off");
  for (int round = 0; round < rounds; ++round)
    for (int clients : {1, 4, 16}) {
      const int requests = std::max(8, 3 * clients);
      load(batching.port(), 1, 1, steps, frames);  // warm-up
      Result a = load(batching.port(), clients, requests, steps, frames);
      Result b = load(single.port(), clients, requests, steps, frames);
      std::printf("%8d | %8.2f %6.2fs %6.2fs (%5.1f)      | %8.2f %6.2fs %6.2fs             | %5.2fx%s\n", clients,
                  a.rps, a.p50, a.p99, a.mean_batch, b.rps, b.p50, b.p99, b.rps > 0 ? a.rps / b.rps : 0.0,
                  a.failed + b.failed ? "  (some requests failed)" : "");
      const Json params = {{"run", argv[1]}, {"clients", clients}, {"requests", requests},
                           {"steps", steps}, {"frames", frames},   {"max_batch", on.host.max_batch}};
      bench::record("serve_bench", "requests/s, batching on", a.rps, "1/s", params);
      bench::record("serve_bench", "requests/s, batching off", b.rps, "1/s", params);
      if (b.rps > 0) bench::record("serve_bench", "batching on / off, requests/s", a.rps / b.rps, "ratio", params);
      bench::record("serve_bench", "mean batch, batching on", a.mean_batch, "requests", params);
    }
  return 0;
}
