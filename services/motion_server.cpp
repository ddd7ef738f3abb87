#include "services/motion_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <algorithm>

#include <atomic>
#include <chrono>
#include <future>

#include "effort/v1/motion.grpc.pb.h"
#include "framework/core/log.h"
#include "framework/motion/npy.h"
#include "services/http_front.h"
#include "services/motion_api.h"
#include "services/proto_convert.h"
#include "services/request_gate.h"

namespace effort {
namespace {

const char* const kService = "effort.v1.MotionService";

grpc::Status status_of(const Error& e) { return grpc::Status(status_code_of(e.code()), e.what()); }

}  // namespace

/// effort.v1.MotionService over MotionApi: only the translation of calls and status codes.
class MotionServiceImpl final : public v1::MotionService::Service {
 public:
  explicit MotionServiceImpl(MotionApi& api) : api_(api) {}

  grpc::Status Generate(grpc::ServerContext* ctx, const v1::GenerateRequest* req, v1::GenerateResponse* resp) override {
    return guarded([&] { *resp = api_.generate("Generate", *req, call_of(ctx)); });
  }

  grpc::Status GenerateStream(grpc::ServerContext* ctx, const v1::GenerateRequest* req,
                              grpc::ServerWriter<v1::GenerateEvent>* writer) override {
    return streamed(ctx, writer, [&](const Call& c) { return api_.generate("GenerateStream", *req, c); });
  }

  grpc::Status Edit(grpc::ServerContext* ctx, const v1::EditRequest* req, v1::EditResponse* resp) override {
    return guarded([&] { *resp = api_.edit("Edit", *req, call_of(ctx)); });
  }

  grpc::Status EditStream(grpc::ServerContext* ctx, const v1::EditRequest* req,
                          grpc::ServerWriter<v1::EditEvent>* writer) override {
    return streamed(ctx, writer, [&](const Call& c) { return api_.edit("EditStream", *req, c); });
  }

  grpc::Status Transfer(grpc::ServerContext* ctx, const v1::TransferRequest* req, v1::TransferResponse* resp) override {
    return guarded([&] { *resp = api_.transfer(*req, call_of(ctx)); });
  }

  grpc::Status ComputeEffort(grpc::ServerContext* ctx, const v1::ComputeEffortRequest* req,
                             v1::ComputeEffortResponse* resp) override {
    return guarded([&] { *resp = api_.compute_effort(*req, call_of(ctx)); });
  }

  grpc::Status GetModelInfo(grpc::ServerContext* ctx, const v1::GetModelInfoRequest*, v1::ModelInfo* info) override {
    return guarded([&] { *info = api_.model_info(call_of(ctx)); });
  }

 private:
  static Call call_of(grpc::ServerContext* ctx) {
    Call c;
    c.transport = "grpc";
    auto it = ctx->client_metadata().find("authorization");
    if (it != ctx->client_metadata().end()) c.authorization.assign(it->second.data(), it->second.size());
    // The deadline first: gRPC also marks a call whose deadline passed as cancelled. And the
    // client's own timer usually fires first: its cancel arrives a transit time before this
    // server's copy of the deadline (taken on receipt), so a cancel that close to the deadline
    // is the deadline (within a quarter of the call's time, at most 1 s).
    const auto created = std::chrono::system_clock::now();
    c.check = [ctx, created]() -> std::optional<ErrorCode> {
      const auto now = std::chrono::system_clock::now(), deadline = ctx->deadline();
      if (now > deadline) return ErrorCode::kDeadlineExceeded;
      if (!ctx->IsCancelled()) return std::nullopt;
      const auto margin =
          std::min<std::chrono::system_clock::duration>(std::chrono::seconds(1), (deadline - created) / 4);
      return now > deadline - margin ? ErrorCode::kDeadlineExceeded : ErrorCode::kCancelled;
    };
    return c;
  }

  /// A step event per DDIM step, then the result: `run(call)` answers the call. The host's worker
  /// only records the step; this thread writes, so a slow client never holds up the batch it is
  /// sampled in.
  template <class Event, class F>
  static grpc::Status streamed(grpc::ServerContext* ctx, grpc::ServerWriter<Event>* writer, F&& run) {
    return guarded([&] {
      std::atomic<int> step{0}, steps{0};
      Call call = call_of(ctx);
      call.report = [&](int s, int n) { steps = n, step = s; };
      auto result = std::async(std::launch::async, [&] { return run(call); });
      int sent = 0;
      auto send_steps = [&] {
        for (int s = step; sent < s;) {
          Event ev;
          ev.set_step(++sent);
          ev.set_steps(steps);
          writer->Write(ev);
        }
      };
      while (result.wait_for(std::chrono::milliseconds(10)) != std::future_status::ready) send_steps();
      auto g = result.get();
      send_steps();
      Event ev;
      *ev.mutable_result() = std::move(g);
      writer->Write(ev);
    });
  }

  template <class F>
  static grpc::Status guarded(F&& body) {
    try {
      body();
      return grpc::Status::OK;
    } catch (const Error& e) {
      return status_of(e);
    } catch (const std::exception& e) {
      return grpc::Status(grpc::StatusCode::INTERNAL, e.what());
    }
  }

  MotionApi& api_;
};

struct MotionServer::Impl {
  std::unique_ptr<MotionApi> api;
  std::unique_ptr<MotionServiceImpl> service;
  std::unique_ptr<MotionHost> host;
  std::unique_ptr<grpc::Server> server;
  std::unique_ptr<HttpFront> http;
  std::unique_ptr<HttpFront> metrics;  // GET /metrics alone (--metrics)
  int port = 0;
  std::atomic<bool> stopped{false};
  std::promise<void> done;
  std::shared_future<void> finished = done.get_future().share();

  void set_health(bool serving) {
    if (!server) return;
    if (auto* health = server->GetHealthCheckService()) {
      health->SetServingStatus(serving);
      health->SetServingStatus(kService, serving);
    }
  }
};

MotionServer::MotionServer(const std::string& run_dir, const ServeOptions& o) : impl_(std::make_unique<Impl>()) {
  if (o.tls_cert.empty() != o.tls_key.empty())
    throw Error(ErrorCode::kInvalidArgument, "serve", "--tls-cert and --tls-key go together");
  if (o.address.empty() && o.http_address.empty())
    throw Error(ErrorCode::kInvalidArgument, "serve", "neither a gRPC nor an HTTP address was given");
  // Every address other machines can reach needs the token, or the explicit flag and a warning.
  for (const auto& [flag, address] : {std::pair<const char*, std::string>{"--address", o.address},
                                      {"--http", o.http_address},
                                      {"--metrics", o.metrics_address}}) {
    if (address.empty() || loopback_address(address) || !o.token.empty()) continue;
    if (!o.allow_unauthenticated)
      throw Error(ErrorCode::kInvalidArgument, flag,
                  address +
                      " can be reached from other machines and no --token-file was given: anyone who reaches it "
                      "could generate, import and edit. Give --token-file FILE, or --allow-unauthenticated to "
                      "serve it open anyway");
    log::warn(flag, " ", address,
              " without a token (--allow-unauthenticated): anyone who can reach this machine on that port can "
              "generate, import and edit");
  }
  for (const auto& h : o.allowed_hosts)
    if (h.empty() || h == "." || h.find_first_of(":/ ") != std::string::npos)
      throw Error(ErrorCode::kInvalidArgument, "--allowed-host",
                  "'" + h +
                      "' is not a host name (give a name such as studio.example.org or .example.org, with no "
                      "scheme or port)");
  impl_->api = std::make_unique<MotionApi>(o.token);
  if (!o.address.empty()) {
    impl_->service = std::make_unique<MotionServiceImpl>(*impl_->api);
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder b;
    std::shared_ptr<grpc::ServerCredentials> creds = grpc::InsecureServerCredentials();
    if (!o.tls_cert.empty()) {
      grpc::SslServerCredentialsOptions ssl;
      ssl.pem_key_cert_pairs.push_back({read_file(o.tls_key), read_file(o.tls_cert)});
      creds = grpc::SslServerCredentials(ssl);
    }
    b.AddListeningPort(o.address, creds, &impl_->port);
    // gRPC sets SO_REUSEPORT by default, so a second server on a port in use starts and the
    // kernel splits the clients between the two: refuse it instead.
    b.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
    b.SetMaxReceiveMessageSize(static_cast<int>(o.max_message_bytes));
    b.SetMaxSendMessageSize(static_cast<int>(o.max_message_bytes));
    b.RegisterService(impl_->service.get());
    impl_->server = b.BuildAndStart();
    if (!impl_->server || impl_->port == 0)
      throw Error(
          ErrorCode::kIo, o.address,
          "cannot listen there: the port is in use (another server?) or this is not an address of this machine");
    impl_->set_health(false);
    log::info("listening on port ", impl_->port, " (", o.address, o.tls_cert.empty() ? ", plaintext" : ", TLS",
              o.token.empty() ? "" : ", bearer token", "); loading ", run_dir);
  }
  if (!o.http_address.empty()) {
    HttpOptions h;
    h.address = o.http_address;
    h.web_dir = o.web_dir;
    h.request_timeout_s = o.http_request_timeout_s;
    h.request_read_s = o.http_read_timeout_s;
    h.max_body_bytes = o.max_message_bytes;
    h.gate.allowed_hosts = o.allowed_hosts;
    h.threads = static_cast<size_t>(std::min(o.host.max_inflight + 8, 512));
    h.tls_cert = o.tls_cert;
    h.tls_key = o.tls_key;
    impl_->http = std::make_unique<HttpFront>(*impl_->api, h);
  }
  if (!o.metrics_address.empty()) {
    HttpOptions h;
    h.address = o.metrics_address;
    h.metrics_only = true;
    h.threads = 4;
    h.gate.allowed_hosts = o.allowed_hosts;
    impl_->metrics = std::make_unique<HttpFront>(*impl_->api, h);
  }
  impl_->host = std::make_unique<MotionHost>(run_dir, o.host);
  impl_->api->attach(impl_->host.get());
  impl_->set_health(true);
  log::info("serving ", run_dir, " (max batch ", o.host.max_batch, ", queue delay ", o.host.max_queue_delay_ms, " ms, ",
            o.host.max_inflight, " in flight)");
}

MotionServer::~MotionServer() { shutdown(); }

int MotionServer::port() const { return impl_->port; }
int MotionServer::http_port() const { return impl_->http ? impl_->http->port() : 0; }
int MotionServer::metrics_port() const { return impl_->metrics ? impl_->metrics->port() : 0; }

void MotionServer::shutdown() {
  if (impl_->stopped.exchange(true)) return;
  impl_->set_health(false);
  // New HTTP calls get 503 from now on, while gRPC waits below for the calls it has taken.
  if (impl_->http) impl_->http->begin_stop(60);
  // The gRPC server keeps answering while the requests in flight finish (a minute at most): a
  // load balancer's health check sees NOT_SERVING and new generation calls get UNAVAILABLE,
  // rather than connections refused.
  const auto deadline = std::chrono::system_clock::now() + std::chrono::seconds(60);
  if (impl_->host) impl_->host->drain(std::chrono::seconds(60));
  // Then new calls are refused; handlers still writing their answers (or computing effort) have
  // what is left of the minute, and at least a second, before they are cancelled.
  if (impl_->server)
    impl_->server->Shutdown(std::max(deadline, std::chrono::system_clock::now() + std::chrono::seconds(1)));
  if (impl_->host) impl_->host->drain();
  // After the drain: HTTP requests in flight have had their answers (new ones got 503).
  if (impl_->http) impl_->http->stop();
  if (impl_->metrics) impl_->metrics->stop();  // scraped to the end
  impl_->done.set_value();
}

void MotionServer::wait() {
  if (impl_->server) impl_->server->Wait();
  impl_->finished.wait();
}

}  // namespace effort
