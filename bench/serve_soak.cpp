// A soak of the server (not a timed test): one in-process `effort serve` with gRPC and HTTP on
// 127.0.0.1, 16 clients x 1,000 requests mixed over the two transports, with cancellations,
// deadlines that pass, bad requests and a few effort-term requests sprinkled in. Every answer must
// be OK or the status its kind expects; resident memory after warm-up (the first tenth of the
// requests) must grow less than 5 %; p50/p99 latency per transport are printed.
// Usage: serve_soak RUN_DIR [--clients 16] [--requests 1000] [--steps 2] [--frames 24]
#include <grpcpp/grpcpp.h>
#include <httplib.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_main.h"
#include "bench/bench_results.h"
#include "effort/v1/motion.grpc.pb.h"
#include "framework/core/log.h"
#include "services/motion_server.h"

using namespace effort;
using Clock = std::chrono::steady_clock;

namespace {

long rss_kib() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

// What each request is, and so which answers are right for it.
enum class Kind { kPlain, kTerm, kBad, kDeadline, kCancel };
const char* name(Kind k) {
  switch (k) {
    case Kind::kPlain:
      return "plain";
    case Kind::kTerm:
      return "effort term";
    case Kind::kBad:
      return "bad request";
    case Kind::kDeadline:
      return "deadline";
    default:
      return "cancelled";
  }
}
Kind kind_of(int i) {
  const int r = i % 20;
  return r == 3    ? Kind::kBad
         : r == 7  ? Kind::kDeadline
         : r == 11 ? Kind::kCancel
         : r == 15 ? Kind::kTerm
                   : Kind::kPlain;
}

struct Tally {
  std::mutex mu;
  std::map<std::string, int> outcomes;  // "transport kind: status" -> count
  std::vector<double> grpc_ms, http_ms;
  int unexpected = 0;
  std::vector<std::string> examples;
  void add(const std::string& transport, Kind k, const std::string& status, bool expected, double ms) {
    std::lock_guard<std::mutex> l(mu);
    ++outcomes[transport + " " + name(k) + ": " + status];
    if (!expected) {
      ++unexpected;
      if (examples.size() < 5) examples.push_back(transport + " " + name(k) + ": " + status);
    }
    if ((status == "OK" || status == "200") && k == Kind::kPlain)
      (transport == "grpc" ? grpc_ms : http_ms).push_back(ms);
  }
};

std::string code_name(grpc::StatusCode c) {
  switch (c) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    default:
      return "status " + std::to_string(static_cast<int>(c));
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

void grpc_request(v1::MotionService::Stub& stub, int i, Kind k, int steps, int frames, Tally& t) {
  v1::GenerateRequest r;
  r.set_prompt(i % 2 ? "a person waves both hands" : "a person walks forward");
  r.set_frames(k == Kind::kBad ? 5000 : frames);
  r.set_steps(steps);
  r.set_seed(static_cast<uint64_t>(i));
  r.set_effort_term(k == Kind::kTerm ? 1.0f : 0.0f);
  (*r.mutable_regions())["left_upper"].set_scale(0.7f + 0.1f * static_cast<float>(i % 7));
  grpc::ClientContext ctx;
  if (k == Kind::kDeadline) ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(2));
  std::thread canceller;
  if (k == Kind::kCancel)
    canceller = std::thread([&ctx] {
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
      ctx.TryCancel();
    });
  v1::GenerateResponse g;
  const auto s = Clock::now();
  grpc::Status st = stub.Generate(&ctx, r, &g);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - s).count();
  if (canceller.joinable()) canceller.join();
  const auto code = st.error_code();
  bool expected = false;
  switch (k) {
    case Kind::kPlain:
    case Kind::kTerm:
      expected = st.ok() && g.motion().frames() == frames;
      break;
    case Kind::kBad:
      expected = code == grpc::StatusCode::INVALID_ARGUMENT;
      break;
    case Kind::kDeadline:
      expected = st.ok() || code == grpc::StatusCode::DEADLINE_EXCEEDED;
      break;
    case Kind::kCancel:
      expected = st.ok() || code == grpc::StatusCode::CANCELLED;
      break;
  }
  t.add("grpc", k, code_name(code), expected, ms);
}

void http_request(httplib::Client& cli, int i, Kind k, int steps, int frames, Tally& t) {
  // HTTP has no per-call deadline or cancel: a client that gives up closes the connection (a
  // read timeout), which the server must survive; the server answers nobody.
  const bool gives_up = k == Kind::kDeadline || k == Kind::kCancel;
  const std::string body = std::string("{\"prompt\": \"") + (i % 2 ? "a person kicks" : "a person bows") +
                           "\", \"frames\": " + std::to_string(k == Kind::kBad ? 5000 : frames) +
                           ", \"steps\": " + std::to_string(steps) + ", \"seed\": " + std::to_string(i) +
                           ", \"effort_term\": " + (k == Kind::kTerm ? "1" : "0") +
                           ", \"regions\": {\"right_upper\": {\"scale\": 1.2}}}";
  cli.set_read_timeout(gives_up ? std::chrono::milliseconds(2) : std::chrono::milliseconds(120000));
  const auto s = Clock::now();
  auto res = cli.Post("/api/generate", body, "application/json");
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - s).count();
  const int status = res ? res->status : 0;
  bool expected = false;
  switch (k) {
    case Kind::kPlain:
    case Kind::kTerm:
      expected = status == 200 && res->body.find("\"motion\"") != std::string::npos;
      break;
    case Kind::kBad:
      expected = status == 400;
      break;
    default:
      expected = status == 200 || status == 0;
      break;
  }
  t.add("http", k, status ? std::to_string(status) : "gave up", expected, ms);
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, int> flags{{"clients", 16}, {"requests", 1000}, {"steps", 2}, {"frames", 24}};
  if (!bench::start(argc, argv, "serve_soak RUN_DIR [--clients 16] [--requests 1000] [--steps 2] [--frames 24]", flags))
    return 2;
  const int clients = flags["clients"], requests = flags["requests"], steps = flags["steps"], frames = flags["frames"];
  torch::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  log::set_level(log::Level::kWarn);
  const char* core = std::getenv("OPENBLAS_CORETYPE");
  ServeOptions o;
  o.address = "127.0.0.1:0";
  o.http_address = "127.0.0.1:0";
  o.host.max_batch = 16;
  o.host.max_inflight = 4 * clients;
  MotionServer server(argv[1], o);
  std::printf(
      "soak of %s: %d clients x %d requests (gRPC and HTTP alternating; 1 in 20 each bad, past a 2 ms deadline, "
      "cancelled "
      "after 3 ms, with the effort term), %d frames, %d DDIM steps, %d torch threads, OPENBLAS_CORETYPE=%s\n",
      argv[1], clients, requests, frames, steps, torch::get_num_threads(), core ? core : "(unset)");
  Tally tally;
  std::atomic<long> done{0};
  std::atomic<long> rss_warm{0};
  const long total = static_cast<long>(clients) * requests;
  const long rss_start = rss_kib();
  const auto t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&, c] {
      auto stub = v1::MotionService::NewStub(
          grpc::CreateChannel("127.0.0.1:" + std::to_string(server.port()), grpc::InsecureChannelCredentials()));
      httplib::Client http("127.0.0.1", server.http_port());
      for (int i = 0; i < requests; ++i) {
        const int id = c * requests + i;
        if ((i + c) % 2)
          grpc_request(*stub, id, kind_of(id), steps, frames, tally);
        else
          http_request(http, id, kind_of(id), steps, frames, tally);
        const long n = ++done;
        if (n == total / 10) rss_warm = rss_kib();
        if (n % 1000 == 0)
          std::printf("  %ld/%ld requests, %.0f s, RSS %.1f MiB\n", n, total,
                      std::chrono::duration<double>(Clock::now() - t0).count(), rss_kib() / 1024.0);
      }
    });
  for (auto& t : threads) t.join();
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const long rss_end = rss_kib();
  server.shutdown();
  std::printf("\n%-44s %8s\n", "outcome", "count");
  for (const auto& [k, n] : tally.outcomes) std::printf("%-44s %8d\n", k.c_str(), n);
  const double growth =
      rss_warm > 0 ? 100.0 * static_cast<double>(rss_end - rss_warm) / static_cast<double>(rss_warm) : 0;
  std::printf("\n%ld requests in %.0f s (%.1f/s); unexpected outcomes: %d\n", total, wall,
              static_cast<double>(total) / wall, tally.unexpected);
  for (const auto& e : tally.examples) std::printf("  e.g. %s\n", e.c_str());
  std::printf("plain requests' latency: gRPC p50 %.0f ms p99 %.0f ms; HTTP p50 %.0f ms p99 %.0f ms\n",
              percentile(tally.grpc_ms, 0.5), percentile(tally.grpc_ms, 0.99), percentile(tally.http_ms, 0.5),
              percentile(tally.http_ms, 0.99));
  std::printf(
      "RSS: %.1f MiB at start, %.1f MiB after warm-up, %.1f MiB at the end: %+.2f %% after warm-up (limit 5 %%)\n",
      rss_start / 1024.0, rss_warm / 1024.0, rss_end / 1024.0, growth);
  const bool pass = tally.unexpected == 0 && growth < 5.0;
  const Json params = {{"run", argv[1]}, {"clients", clients}, {"requests_per_client", requests},
                       {"steps", steps}, {"frames", frames},   {"requests_sent", total}};
  bench::record("serve_soak", "RSS growth after warm-up", growth, "%", params);
  bench::record("serve_soak", "unexpected outcomes", tally.unexpected, "requests", params);
  std::printf("%s\n", pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}
