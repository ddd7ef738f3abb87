#include "services/service_metrics.h"

#include <sstream>

#include "framework/core/strings.h"
#include "services/motion_host.h"

namespace effort {
namespace {

const std::vector<double> kSeconds = {0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120, 300, 600};
const std::vector<double> kBatch = {1, 2, 4, 8, 16, 32, 64, 128, 256};

std::string number(double v) { return significant(v, 12); }

// A label value as the text format writes it: backslash, quote and newline escaped.
std::string quoted(const std::string& v) {
  std::string out = "\"";
  for (char c : v) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

void histogram_lines(std::ostringstream& o, const std::string& name, const std::string& labels, const Histogram& h) {
  long cumulative = 0;
  const std::string sep = labels.empty() ? "" : labels + ",";
  for (size_t i = 0; i < h.bounds.size(); ++i) {
    cumulative += h.counts[i];
    o << name << "_bucket{" << sep << "le=\"" << number(h.bounds[i]) << "\"} " << cumulative << "\n";
  }
  o << name << "_bucket{" << sep << "le=\"+Inf\"} " << h.count << "\n";
  o << name << "_sum" << (labels.empty() ? "" : "{" + labels + "}") << " " << number(h.sum) << "\n";
  o << name << "_count" << (labels.empty() ? "" : "{" + labels + "}") << " " << h.count << "\n";
}

}  // namespace

Histogram::Histogram(std::vector<double> b) : bounds(std::move(b)), counts(bounds.size() + 1, 0) {}

void Histogram::observe(double v) {
  size_t i = 0;
  while (i < bounds.size() && v > bounds[i]) ++i;
  ++counts[i];
  sum += v;
  ++count;
}

ServiceMetrics::ServiceMetrics() : queue_wait_(kSeconds), batch_size_(kBatch) {}

void ServiceMetrics::request(const std::string& transport, const std::string& rpc, const std::string& status,
                             double seconds) {
  std::lock_guard<std::mutex> l(mu_);
  ++requests_[{transport, rpc, status}];
  if (seconds >= 0) latency_.try_emplace(rpc, kSeconds).first->second.observe(seconds);
}

void ServiceMetrics::sampled(double queue_s, int batch_size) {
  std::lock_guard<std::mutex> l(mu_);
  queue_wait_.observe(queue_s);
  batch_size_.observe(batch_size);
}

void ServiceMetrics::stopped(const std::string& rpc, const std::string& status, int steps_done) {
  std::lock_guard<std::mutex> l(mu_);
  ++stopped_[{rpc, status, steps_done > 0 ? "sampling" : "queued"}];
}

std::string ServiceMetrics::text(const MotionHost* host) const {
  std::ostringstream o;
  std::lock_guard<std::mutex> l(mu_);
  o << "# HELP effort_requests_total Requests answered, by transport, RPC and status (gRPC's names).\n"
    << "# TYPE effort_requests_total counter\n";
  for (const auto& [k, n] : requests_)
    o << "effort_requests_total{transport=" << quoted(k[0]) << ",rpc=" << quoted(k[1]) << ",status=" << quoted(k[2])
      << "} " << n << "\n";
  o << "# HELP effort_request_seconds Time from a request's arrival to its answer, by RPC.\n"
    << "# TYPE effort_request_seconds histogram\n";
  for (const auto& [rpc, h] : latency_) histogram_lines(o, "effort_request_seconds", "rpc=" + quoted(rpc), h);
  o << "# HELP effort_queue_wait_seconds Time a sampling request waited before its batch started.\n"
    << "# TYPE effort_queue_wait_seconds histogram\n";
  histogram_lines(o, "effort_queue_wait_seconds", "", queue_wait_);
  o << "# HELP effort_batch_size The size of the batch each sampling request was sampled in (observed once per "
       "request).\n# TYPE effort_batch_size histogram\n";
  histogram_lines(o, "effort_batch_size", "", batch_size_);
  o << "# HELP effort_stopped_total Requests cancelled or past their deadline, by RPC, status and stage (queued "
       "or sampling).\n# TYPE effort_stopped_total counter\n";
  for (const auto& [k, n] : stopped_)
    o << "effort_stopped_total{rpc=" << quoted(k[0]) << ",status=" << quoted(k[1]) << ",stage=" << quoted(k[2]) << "} "
      << n << "\n";
  o << "# HELP effort_sampler_steps_total DDIM steps computed, one per request per step.\n"
    << "# TYPE effort_sampler_steps_total counter\n"
    << "effort_sampler_steps_total " << (host ? host->steps_computed() : 0) << "\n"
    << "# HELP effort_inflight_requests Requests holding a slot (queued, sampling, or reading an upload).\n"
    << "# TYPE effort_inflight_requests gauge\n"
    << "effort_inflight_requests " << (host ? host->inflight() : 0) << "\n"
    << "# HELP effort_queued_requests Requests waiting for the sampler.\n# TYPE effort_queued_requests gauge\n"
    << "effort_queued_requests " << (host ? host->queued() : 0) << "\n"
    << "# HELP effort_model_loaded Whether the model is loaded and serving.\n# TYPE effort_model_loaded gauge\n"
    << "effort_model_loaded " << (host ? 1 : 0) << "\n";
  return o.str();
}

}  // namespace effort
