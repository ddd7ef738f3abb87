// effort serve --run DIR [--address 127.0.0.1:50051|none] [--http 127.0.0.1:8080] [--web-dir D] [--http-timeout S]
// [--http-read-timeout S]
//   [--max-batch 8] [--max-queue-delay-ms 5] [--max-inflight 64] [--max-memory MB] [--threads N] [--token-file F]
//   [--tls-cert F --tls-key F] [--allowed-host NAME ...] [--allow-unauthenticated]
#include <signal.h>

#include <cstdio>

#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/shared_data.h"
#include "framework/core/strings.h"
#include "framework/motion/npy.h"
#include "services/motion_server.h"
#include "tools/effort/command.h"
#include "tools/effort/torch_threads.h"

namespace effort::cli {
namespace {

int run_serve(const std::vector<std::string>& argv) {
  Args args(
      argv,
      {"run", "address", "http", "web-dir", "http-timeout", "http-read-timeout", "max-batch", "max-queue-delay-ms",
       "max-inflight", "max-memory", "threads", "token-file", "tls-cert", "tls-key", "allowed-host", "metrics"},
      {"allow-unauthenticated"}, "serve");
  ServeOptions o;
  o.address = args.get("address", "127.0.0.1:50051");
  if (o.address == "none") o.address.clear();
  o.http_address = args.get("http");
  // The studio's page lies beside the program (BUILD/web, or PREFIX/share/effort/web when
  // installed); --web-dir serves another.
  o.web_dir = args.has("web-dir") ? args.get("web-dir") : program_resource_dir("web");
  if (args.has("http-timeout")) {
    o.http_request_timeout_s = parse_double(args.get("http-timeout"), "--http-timeout");
    if (!(o.http_request_timeout_s > 0 && o.http_request_timeout_s <= 86400))
      throw Error(ErrorCode::kInvalidArgument, "--http-timeout", "must be in (0, 86400] seconds");
  }
  if (args.has("http-read-timeout")) {
    o.http_read_timeout_s = parse_double(args.get("http-read-timeout"), "--http-read-timeout");
    if (!(o.http_read_timeout_s >= 0.1 && o.http_read_timeout_s <= 3600))
      throw Error(ErrorCode::kInvalidArgument, "--http-read-timeout", "must be in [0.1, 3600] seconds");
  }
  if (o.address.empty() && o.http_address.empty())
    throw Error(ErrorCode::kInvalidArgument, "serve", "--address none needs --http HOST:PORT");
  o.host.max_batch = args.integer("max-batch", 8, 1, 256);
  o.host.max_inflight = args.integer("max-inflight", 64, 1, 100000);
  if (args.has("max-memory")) {
    o.host.max_memory_mb = parse_double(args.get("max-memory"), "--max-memory");
    if (!(o.host.max_memory_mb >= 1 && o.host.max_memory_mb <= 1e9))
      throw Error(ErrorCode::kInvalidArgument, "--max-memory", "must be in [1, 1e9] MB");
  }
  o.host.max_queue_delay_ms =
      args.has("max-queue-delay-ms") ? parse_double(args.get("max-queue-delay-ms"), "--max-queue-delay-ms") : 5;
  if (!(o.host.max_queue_delay_ms >= 0 && o.host.max_queue_delay_ms <= 10000))
    throw Error(ErrorCode::kInvalidArgument, "--max-queue-delay-ms", "must be in [0, 10000]");
  if (args.has("token-file")) {
    o.token = trim(read_file(args.get("token-file")));
    if (o.token.empty()) throw Error(ErrorCode::kInvalidArgument, args.get("token-file"), "the token file is empty");
  }
  o.allow_unauthenticated = args.has("allow-unauthenticated");
  o.metrics_address = args.get("metrics");
  o.allowed_hosts = args.all("allowed-host");
  o.tls_cert = args.get("tls-cert");
  o.tls_key = args.get("tls-key");
  // SIGTERM and SIGINT are taken by this thread alone: blocked before torch or gRPC start any
  // thread of their own (threads inherit the mask).
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  set_torch_threads(args.integer("threads", 0, 0, 1024));
  MotionServer server(args.require("run"), o);
  if (server.port()) std::printf("effort serve: listening on port %d\n", server.port());
  if (server.http_port())
    std::printf("effort serve: http on port %d (open %s://%s:%d/)\n", server.http_port(),
                o.tls_cert.empty() ? "http" : "https", o.http_address.substr(0, o.http_address.rfind(':')).c_str(),
                server.http_port());
  if (server.metrics_port()) std::printf("effort serve: metrics on port %d (/metrics)\n", server.metrics_port());
  std::fflush(stdout);
  int sig = 0;
  sigwait(&stop, &sig);
  log::info("serve: ", strsignal(sig), "; finishing the requests in flight");
  server.shutdown();
  log::info("serve: stopped");
  return 0;
}

}  // namespace
EFFORT_COMMAND("serve",
               "serve a trained run over gRPC (effort.v1.MotionService, health, reflection) and/or HTTP (the web "
               "studio and its JSON API)",
               "effort serve --run DIR [--address 127.0.0.1:50051|none] [--http 127.0.0.1:8080] [--web-dir DIR] "
               "[--http-timeout 600] [--http-read-timeout 60] [--max-batch 8] [--max-queue-delay-ms 5]\n"
               "       [--max-inflight 64] [--max-memory MB]"
               " [--threads N] [--token-file F] [--tls-cert F --tls-key F] [--allowed-host NAME ...] "
               "[--allow-unauthenticated] [--metrics HOST:PORT]\n\n"
               "  An --http address other machines can reach (0.0.0.0, a LAN address) needs --token-file, or\n"
               "  --allow-unauthenticated to serve it open. The HTTP front answers a Host that is an IP address,\n"
               "  localhost or an --allowed-host NAME (.NAME: NAME and every name under it; a reverse proxy's\n"
               "  public name goes here), and takes a browser's POST only from its own page or an allowed host.\n"
               "  --tls-cert/--tls-key serve gRPC over TLS and --http as HTTPS.\n"
               "  GET /metrics on the --http address (or, for a gRPC-only server, on --metrics HOST:PORT) is the\n"
               "  Prometheus text of requests, latencies, batches, stops, in-flight work and sampler steps.\n"
               "  A client must send its whole request within --http-read-timeout seconds. Each request's tensor\n"
               "  memory is estimated from probes sampled at load: one over --max-memory MB (default: half this\n"
               "  machine's memory) is refused with RESOURCE_EXHAUSTED, and a batch is filled only up to it.",
               run_serve);
}  // namespace effort::cli
