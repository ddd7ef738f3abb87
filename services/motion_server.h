#pragma once
// The network front ends of a MotionHost, sharing one loaded model and one MotionApi:
// - gRPC: effort.v1.MotionService, the standard grpc.health.v1 Health (SERVING once the model is
//   loaded, NOT_SERVING while shutting down) and server reflection; optional TLS;
// - HTTP: the web studio's page and its JSON API (services/http_front.h).
// An optional bearer token guards both (compared in constant time; health stays open); one
// structured log line per request.
#include <memory>
#include <string>
#include <vector>

#include "services/motion_host.h"

namespace effort {

struct ServeOptions {
  std::string address = "127.0.0.1:50051";  // gRPC; "" for none; port 0 picks a free one (see port())
  std::string http_address;                 // HTTP; "" for none; port 0 picks a free one (see http_port())
  std::string metrics_address;              // GET /metrics alone over HTTP; "" for none (see metrics_port())
  std::string web_dir;                      // the built web studio the HTTP front end serves
  double http_request_timeout_s = 600;      // an HTTP generation still running after this gets 504
  double http_read_timeout_s = 60;          // an HTTP client must have sent its whole request by then
  std::string token;                        // empty: no authentication
  // An HTTP address other machines can reach is refused without a token unless this is set
  // (then a warning says who can reach it).
  bool allow_unauthenticated = false;
  std::vector<std::string> allowed_hosts;  // Host/Origin names the HTTP front takes besides IPs and localhost
  std::string tls_cert, tls_key;           // PEM files for gRPC; both or neither
  size_t max_message_bytes = 16 << 20;
  HostOptions host;
};

/// Listening servers; construction binds the addresses, then loads the run.
class MotionServer {
 public:
  MotionServer(const std::string& run_dir, const ServeOptions& options);
  ~MotionServer();
  int port() const;          // gRPC (0 if none)
  int http_port() const;     // HTTP (0 if none)
  int metrics_port() const;  // the metrics-only HTTP front (0 if none)
  /// NOT_SERVING, no new requests, in-flight ones finish, then the servers stop.
  void shutdown();
  /// Blocks until shutdown() has finished.
  void wait();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace effort
