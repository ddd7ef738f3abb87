#pragma once
// The HTTP/JSON front end of the motion service, beside or instead of gRPC: the web studio's
// files (a folder built from services/web/) and a small JSON API over the same MotionApi as the
// gRPC server, so validation, limits, batching, the token and the error codes are the same.
//   GET  /api/info                      ModelInfo
//   POST /api/generate                  GenerateRequest -> GenerateResponse
//   POST /api/generate/stream           GenerateRequest -> server-sent events: `step` per DDIM step, then `result`
//   POST /api/edit                      EditRequest -> EditResponse
//   POST /api/edit/stream               EditRequest -> events as /api/generate/stream
//   POST /api/transfer                  TransferRequest -> TransferResponse
//   POST /api/import?format=npy|bvh     a motion file's bytes -> Motion (as the run reads it)
//   POST /api/effort                    ComputeEffortRequest -> ComputeEffortResponse
//   POST /api/export?format=npy|bvh|gif ComputeEffortRequest (its motion) -> the file
//   GET  /metrics                       the server's metrics, Prometheus text (services/service_metrics.h)
// Messages are effort.v1's in the proto3 JSON mapping (field names as in the .proto). Errors are
// {"error": {"code": "INVALID_ARGUMENT", "message": "..."}} with the HTTP status of the code.
// Bodies need a Content-Length within the limit (no chunked or compressed bodies) and the
// Content-Type application/json (the import: application/octet-stream). Every request's Host
// must name this server (services/request_gate.h: 421 otherwise), and a POST from a browser
// page must come from the server's own origin (403 otherwise).
#include <memory>
#include <string>

#include "framework/core/error.h"
#include "services/request_gate.h"

namespace effort {

class MotionApi;

struct HttpOptions {
  std::string address = "127.0.0.1:8080";  // port 0 picks a free one (see port())
  std::string web_dir;                     // the built studio; empty or missing: API only
  size_t max_body_bytes = 16 << 20;
  size_t threads = 72;             // connections served at once (the host's in-flight limit and a few)
  double request_timeout_s = 600;  // a generation still running after this ends with 504
  double request_read_s = 60;      // a client must have sent its whole request (headers and body) by then
  RequestGate gate;                // which Host and Origin names are taken besides the defaults
  bool metrics_only = false;       // serve GET /metrics alone (beside a gRPC-only server)
  std::string tls_cert, tls_key;   // PEM files: HTTPS (both or neither)
};

/// HTTP status of an error code: 400, 401, 404, 429, 499 (cancelled), 503, 504 or 500.
int http_status_of(ErrorCode code);

/// A listening HTTP server on its own threads; construction binds the address.
class HttpFront {
 public:
  HttpFront(MotionApi& api, const HttpOptions& options);
  ~HttpFront();
  int port() const;
  /// Whether the studio's page is served (its folder has an index.html).
  bool has_page() const;
  /// New API calls get 503 from now on; work still running after `grace_s` ends with 503.
  void begin_stop(double grace_s);
  void stop();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace effort
