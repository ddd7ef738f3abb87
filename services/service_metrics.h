#pragma once
// What the server has done, in the Prometheus text format (served at /metrics): requests by RPC,
// transport and status, latency and queue-wait histograms, batch sizes, requests stopped early by
// stage, and, from the host, the in-flight and queued gauges and the sampler steps computed.
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace effort {

class MotionHost;

/// Cumulative counters of a histogram over fixed upper bounds (seconds, or a batch size).
struct Histogram {
  explicit Histogram(std::vector<double> bounds);
  void observe(double v);
  std::vector<double> bounds;
  std::vector<long> counts;  // per bound, not cumulative; the last one is +Inf
  double sum = 0;
  long count = 0;
};

/// The counters one MotionApi keeps; thread-safe.
class ServiceMetrics {
 public:
  ServiceMetrics();
  /// A request answered (or refused) with `status` (a gRPC status name) after `seconds` (< 0: refused
  /// before it was timed, counted but kept out of the latency histogram).
  void request(const std::string& transport, const std::string& rpc, const std::string& status, double seconds);
  /// A sampling request's time in the queue and the size of the batch it was sampled in.
  void sampled(double queue_s, int batch_size);
  /// A request cancelled or past its deadline (`status`), and where: "queued" before its first
  /// step, "sampling" after it.
  void stopped(const std::string& rpc, const std::string& status, int steps_done);
  /// Everything, with the host's gauges and steps counter (`host` may be null while loading).
  std::string text(const MotionHost* host) const;

 private:
  mutable std::mutex mu_;
  std::map<std::vector<std::string>, long> requests_;  // {transport, rpc, status}
  std::map<std::vector<std::string>, long> stopped_;   // {rpc, status, stage}
  std::map<std::string, Histogram> latency_;           // by rpc
  Histogram queue_wait_, batch_size_;
};

}  // namespace effort
