#pragma once
// The gRPC front end of a MotionHost: effort.v1.MotionService, the standard grpc.health.v1
// Health (SERVING once the model is loaded, NOT_SERVING while shutting down) and server
// reflection; an optional bearer token (compared in constant time; health stays open) and TLS;
// one structured log line per request.
#include <memory>
#include <string>

#include "services/motion_host.h"

namespace effort {

struct ServeOptions {
  std::string address = "127.0.0.1:50051";  // port 0 picks a free one (see port())
  std::string token;                        // empty: no authentication
  std::string tls_cert, tls_key;            // PEM files; both or neither
  size_t max_message_bytes = 16 << 20;
  HostOptions host;
};

/// A listening server; construction binds the address, then loads the run.
class MotionServer {
 public:
  MotionServer(const std::string& run_dir, const ServeOptions& options);
  ~MotionServer();
  int port() const;
  /// NOT_SERVING, no new requests, in-flight ones finish, then the server stops.
  void shutdown();
  /// Blocks until shutdown() has finished.
  void wait();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace effort
