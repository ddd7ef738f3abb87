#include "services/motion_server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <atomic>
#include <chrono>

#include "effort/v1/motion.grpc.pb.h"
#include "framework/core/log.h"
#include "framework/motion/npy.h"
#include "services/proto_convert.h"

namespace effort {
namespace {

using Clock = std::chrono::steady_clock;
const char* const kService = "effort.v1.MotionService";

bool same_secret(const std::string& a, const std::string& b) {
  // Constant time in the contents: every byte is compared whatever the first difference.
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i % std::max<size_t>(1, b.size())]);
  return diff == 0;
}

grpc::Status status_of(const Error& e) { return grpc::Status(status_code_of(e.code()), e.what()); }

}  // namespace

class MotionServiceImpl final : public v1::MotionService::Service {
 public:
  MotionServiceImpl(std::string token) : token_(std::move(token)) {}
  std::atomic<MotionHost*> host{nullptr};

  grpc::Status Generate(grpc::ServerContext* ctx, const v1::GenerateRequest* req, v1::GenerateResponse* resp) override {
    return serve("Generate", ctx, req, [&](MotionHost& h) {
      Generated g = h.generate(request_from_proto(*req), check_of(ctx));
      fill(g, resp);
      return g;
    });
  }

  grpc::Status GenerateStream(grpc::ServerContext* ctx, const v1::GenerateRequest* req, grpc::ServerWriter<v1::GenerateEvent>* writer) override {
    return serve("GenerateStream", ctx, req, [&](MotionHost& h) {
      // The host's worker only records the step; this thread writes, so a slow client never
      // holds up the batch it is sampled in.
      std::atomic<int> step{0};
      EffortRequest q = request_from_proto(*req);
      auto result = std::async(std::launch::async, [&] { return h.generate(q, check_of(ctx), [&](int s, int) { step = s; }); });
      int sent = 0;
      auto send_steps = [&] {
        for (int s = step; sent < s;) {
          v1::GenerateEvent ev;
          ev.set_step(++sent);
          writer->Write(ev);
        }
      };
      while (result.wait_for(std::chrono::milliseconds(10)) != std::future_status::ready) send_steps();
      Generated g = result.get();
      send_steps();
      v1::GenerateEvent ev;
      fill(g, ev.mutable_result());
      writer->Write(ev);
      return g;
    });
  }

  grpc::Status ComputeEffort(grpc::ServerContext* ctx, const v1::ComputeEffortRequest* req, v1::ComputeEffortResponse* resp) override {
    return simple("ComputeEffort", ctx, [&](MotionHost& h) {
      double fps = 20;
      Joints j = joints_from_proto(req->motion(), 100000, &fps);
      effort_to_proto(h.effort_of(j, fps), resp->mutable_regions());
    });
  }

  grpc::Status GetModelInfo(grpc::ServerContext* ctx, const v1::GetModelInfoRequest*, v1::ModelInfo* info) override {
    return simple("GetModelInfo", ctx, [&](MotionHost& h) {
      const Config& cfg = h.sampler().config();
      const RequestLimits lim = h.sampler().limits();
      const EffortNormaliser& norm = h.sampler().normaliser();
      info->set_name(cfg.at("name").as<std::string>());
      info->set_conditioning(cfg.at("conditioning.type").as<std::string>());
      for (const auto& r : norm.regions) info->add_regions(r);
      effort_to_proto(norm.absolute(std::vector<float>(2 * norm.regions.size(), 1.f), lim.default_frames), info->mutable_baseline());
      info->set_max_frames(lim.max_frames);
      info->set_min_frames(lim.min_frames);
      info->set_frame_multiple(lim.frame_multiple);
      info->set_max_steps(lim.max_steps);
      info->set_default_steps(lim.default_steps);
      info->set_default_guidance(static_cast<float>(lim.default_guidance));
      info->set_max_batch(h.options().max_batch);
    });
  }

 private:
  std::optional<grpc::Status> refuse(grpc::ServerContext* ctx) {
    if (!token_.empty()) {
      auto it = ctx->client_metadata().find("authorization");
      std::string given = it == ctx->client_metadata().end() ? "" : std::string(it->second.data(), it->second.size());
      if (!same_secret(given, "Bearer " + token_)) return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "a valid 'authorization: Bearer <token>' is required");
    }
    if (!host.load()) return grpc::Status(grpc::StatusCode::UNAVAILABLE, "the model is still loading");
    return std::nullopt;
  }

  static RequestCheck check_of(grpc::ServerContext* ctx) {
    return [ctx]() -> std::optional<ErrorCode> {
      if (ctx->IsCancelled()) return ErrorCode::kCancelled;
      if (std::chrono::system_clock::now() > ctx->deadline()) return ErrorCode::kDeadlineExceeded;
      return std::nullopt;
    };
  }

  static void fill(const Generated& g, v1::GenerateResponse* resp) {
    joints_to_proto(g.result.joints, 20.0, resp->mutable_motion());
    effort_to_proto(g.result.requested, resp->mutable_requested());
    effort_to_proto(g.result.measured, resp->mutable_measured());
    resp->set_seconds(g.compute_s);
    resp->set_batch_size(g.batch_size);
  }

  template <class F>
  grpc::Status serve(const char* rpc, grpc::ServerContext* ctx, const v1::GenerateRequest* req, F&& body) {
    const long id = ++ids_;
    const auto t0 = Clock::now();
    grpc::Status st = grpc::Status::OK;
    Generated g;
    if (auto no = refuse(ctx)) st = *no;
    else {
      try {
        g = body(*host.load());
      } catch (const Error& e) {
        st = status_of(e);
      } catch (const std::exception& e) {
        st = grpc::Status(grpc::StatusCode::INTERNAL, e.what());
      }
    }
    log::info("request id=", id, " rpc=", rpc, " frames=", g.result.joints.frames ? g.result.joints.frames : req->frames(), " steps=", req->steps(),
              " batch=", g.batch_size, " queue_ms=", static_cast<long>(g.queue_s * 1000), " compute_ms=", static_cast<long>(g.compute_s * 1000),
              " total_ms=", static_cast<long>(std::chrono::duration<double>(Clock::now() - t0).count() * 1000), " status=", grpc_status_name(st));
    return st;
  }

  template <class F>
  grpc::Status simple(const char* rpc, grpc::ServerContext* ctx, F&& body) {
    const long id = ++ids_;
    grpc::Status st = grpc::Status::OK;
    if (auto no = refuse(ctx)) st = *no;
    else {
      try {
        body(*host.load());
      } catch (const Error& e) {
        st = status_of(e);
      } catch (const std::exception& e) {
        st = grpc::Status(grpc::StatusCode::INTERNAL, e.what());
      }
    }
    log::info("request id=", id, " rpc=", rpc, " status=", grpc_status_name(st));
    return st;
  }

  static std::string grpc_status_name(const grpc::Status& st) {
    static const char* names[] = {"OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT", "DEADLINE_EXCEEDED", "NOT_FOUND", "ALREADY_EXISTS",
                                  "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION", "ABORTED", "OUT_OF_RANGE",
                                  "UNIMPLEMENTED", "INTERNAL", "UNAVAILABLE", "DATA_LOSS", "UNAUTHENTICATED"};
    int c = static_cast<int>(st.error_code());
    return c >= 0 && c <= 16 ? names[c] : std::to_string(c);
  }

  std::string token_;
  std::atomic<long> ids_{0};
};

struct MotionServer::Impl {
  std::unique_ptr<MotionServiceImpl> service;
  std::unique_ptr<MotionHost> host;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  std::atomic<bool> stopped{false};
};

MotionServer::MotionServer(const std::string& run_dir, const ServeOptions& o) : impl_(std::make_unique<Impl>()) {
  if (o.tls_cert.empty() != o.tls_key.empty()) throw Error(ErrorCode::kInvalidArgument, "serve", "--tls-cert and --tls-key go together");
  impl_->service = std::make_unique<MotionServiceImpl>(o.token);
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
  b.SetMaxReceiveMessageSize(static_cast<int>(o.max_message_bytes));
  b.SetMaxSendMessageSize(static_cast<int>(o.max_message_bytes));
  b.RegisterService(impl_->service.get());
  impl_->server = b.BuildAndStart();
  if (!impl_->server || impl_->port == 0) throw Error(ErrorCode::kIo, o.address, "cannot listen there (in use, or not an address of this machine)");
  auto* health = impl_->server->GetHealthCheckService();
  health->SetServingStatus(false);
  health->SetServingStatus(kService, false);
  log::info("listening on port ", impl_->port, " (", o.address, o.tls_cert.empty() ? ", plaintext" : ", TLS", o.token.empty() ? "" : ", bearer token",
            "); loading ", run_dir);
  impl_->host = std::make_unique<MotionHost>(run_dir, o.host);
  impl_->service->host = impl_->host.get();
  health->SetServingStatus(true);
  health->SetServingStatus(kService, true);
  log::info("serving ", run_dir, " (max batch ", o.host.max_batch, ", queue delay ", o.host.max_queue_delay_ms, " ms, ", o.host.max_inflight,
            " in flight)");
}

MotionServer::~MotionServer() { shutdown(); }

int MotionServer::port() const { return impl_->port; }

void MotionServer::shutdown() {
  if (impl_->stopped.exchange(true)) return;
  if (auto* health = impl_->server->GetHealthCheckService()) {
    health->SetServingStatus(false);
    health->SetServingStatus(kService, false);
  }
  // New calls are refused; calls in flight run to their end (a minute at most).
  impl_->server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(60));
  if (impl_->host) impl_->host->drain();
}

void MotionServer::wait() { impl_->server->Wait(); }

}  // namespace effort
