#pragma once
// The motion service's operations, free of any transport: the gRPC and the HTTP/JSON front ends
// both call these, so the token check, the "still loading" refusal, the request checks and the
// one log line per request are a single code path. Failures are effort::Error; a front end maps
// the code to its own status (gRPC codes, HTTP 400/401/429/503...).
#include <atomic>
#include <string>

#include "effort/v1/motion.pb.h"
#include "services/request_hooks.h"
#include "services/service_metrics.h"

namespace effort {

class MotionHost;

/// What a front end knows about one call.
struct Call {
  const char* transport = "grpc";
  std::string authorization;  // the Authorization header / metadata as given ("" if none)
  RequestCheck check;         // cancellation and deadline, asked between DDIM steps
  StepReport report;          // progress, told after each DDIM step
};

/// The service operations over one MotionHost (attached once the model has loaded).
class MotionApi {
 public:
  explicit MotionApi(std::string token);
  void attach(MotionHost* host) { host_ = host; }

  v1::GenerateResponse generate(const char* rpc, const v1::GenerateRequest& request, const Call& call);
  /// A given motion's effort edited (framework/sampling/motion_edit.h), on the sampling thread by itself.
  v1::EditResponse edit(const char* rpc, const v1::EditRequest& request, const Call& call);
  /// A prompt's content with a given motion's effort (framework/sampling/effort_transfer.h).
  v1::TransferResponse transfer(const v1::TransferRequest& request, const Call& call);
  /// A motion file's bytes ("npy": features or joints; "bvh") as the run reads it: on its
  /// skeleton, 20 fps, at the origin facing +Z (what an edit of it starts from).
  v1::Motion import_motion(const std::string& bytes, const std::string& format, const Call& call);
  v1::ComputeEffortResponse compute_effort(const v1::ComputeEffortRequest& request, const Call& call);
  v1::ModelInfo model_info(const Call& call);
  /// A motion as a file a person can open: "npy" (T x 22 x 3 float32), "bvh" or "gif".
  std::string export_motion(const v1::Motion& motion, const std::string& format, const Call& call);
  /// The log line (and the metrics) of a request a front end refused before it reached these operations.
  void log_refused(const char* rpc, const Call& call, ErrorCode code);
  /// The server's metrics in the Prometheus text format (services/service_metrics.h).
  std::string metrics_text(const Call& call) const;

 private:
  /// Error kUnauthenticated unless the call carries the server's token (when it has one).
  void check_token(const Call& call) const;
  /// The host, or Error kUnauthenticated (bad token) / kUnavailable (still loading).
  MotionHost& admit(const Call& call) const;
  struct Sampled;
  /// A call that samples (generate, edit, transfer), with the one log line of such calls.
  template <class R, class F>
  R sampled(const char* rpc, const Call& call, int asked_frames, int asked_steps, F&& body);
  template <class F>
  auto logged(const char* rpc, const Call& call, F&& body) -> decltype(body());

  std::string token_;
  std::atomic<MotionHost*> host_{nullptr};
  std::atomic<long> ids_{0};
  ServiceMetrics metrics_;
};

}  // namespace effort
