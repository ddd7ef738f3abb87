#pragma once
// The model host behind every service front end (gRPC and HTTP): one trained run, a dynamic
// batcher that samples concurrent requests in one batched pass (bounded by a batch size and a
// queue delay), a limit on work in flight, and a drain for graceful shutdown. Requests come in
// resolved by the framework's one validator (the motion API resolves each once); results come
// from the framework's one sampler. Failures are effort::Error with the code a front end maps to its
// status (invalid argument, resource exhausted, cancelled, deadline exceeded, unavailable).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "framework/core/error.h"
#include "framework/motion/effort_request.h"
#include "framework/motion/joints.h"
#include "framework/sampling/run_sampler.h"
#include "services/request_hooks.h"
#include "services/request_memory.h"

namespace effort {

struct HostOptions {
  int max_batch = 8;
  double max_queue_delay_ms = 5;
  int max_inflight = 64;  // queued and running requests; one more is refused at once
  // The most tensor memory one batch may take (services/request_memory.h): a request needing
  // more alone is refused, a batch is filled only as far as it. 0: half this machine's memory.
  double max_memory_mb = 0;
};

/// One generated motion and how it was made.
struct Generated {
  SampleResult result;
  double compute_s = 0, queue_s = 0;
  int batch_size = 1;
};

/// A loaded run serving generation requests from many threads.
class MotionHost {
 public:
  MotionHost(const std::string& run_dir, HostOptions options);
  ~MotionHost();
  /// Queues `request` (resolved against sampler().limits() by the front end: resolve_request) and
  /// waits; throws Error over the in-flight limit, while draining, or when `check` stops it.
  Generated generate(const SampleRequest& request, const RequestCheck& check = {}, const StepReport& report = {});
  /// Work that needs the sampler to itself (an edit, a transfer): `step(done, steps)` must be
  /// called after each DDIM step and its answer obeyed (false: stop, by throwing).
  using AloneTask = std::function<SampleResult(RunSampler& sampler, const std::function<bool(int, int)>& step)>;
  /// Queues `task` to run on the sampling thread between batches, under the same in-flight
  /// limit, drain and `check` as generate(); waits for it. Its outputs beyond the result are the
  /// task's to capture: it has finished (or never started) when this returns.
  Generated run_alone(AloneTask task, const RequestCheck& check = {}, const StepReport& report = {});
  /// One in-flight slot, held while it lives: work done on the caller's own thread (reading an
  /// upload, measuring or rendering a motion) counts against max_inflight as a generation does,
  /// so that many uploads at once are refused (RESOURCE_EXHAUSTED) rather than all parsed.
  class Slot {
   public:
    Slot(Slot&& o) noexcept : host_(o.host_) { o.host_ = nullptr; }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    Slot& operator=(Slot&&) = delete;
    ~Slot();

   private:
    friend class MotionHost;
    explicit Slot(MotionHost& host) : host_(&host) {}
    MotionHost* host_;
  };
  /// Takes a slot, or throws as enqueue does when none is free or the host drains.
  Slot hold_slot();
  /// Refuses (RESOURCE_EXHAUSTED, with both figures) a request whose estimated memory is over
  /// the limit; generate() checks its own, an edit or a transfer checks its resolved request.
  void check_memory(const SampleRequest& r) const;
  /// The measured cost of requests on this run, and the limit a batch's sum is held under.
  const RequestMemory& memory() const { return *memory_; }
  int64_t memory_limit_bytes() const { return memory_limit_; }
  /// Effort per region of a motion at `fps` (resampled to 20 fps first).
  EffortTable effort_of(const Joints& joints, double fps) const;
  const RunSampler& sampler() const { return *sampler_; }
  /// DDIM steps computed so far, one per request per step (batched or alone).
  long steps_computed() const { return steps_computed_; }
  /// Requests holding a slot, and those of them waiting for the sampler.
  int inflight() const;
  size_t queued() const;
  const HostOptions& options() const { return opt_; }
  /// Stops taking requests; what is queued or running finishes. Returns false if some was still
  /// running after `limit`.
  bool drain(std::chrono::milliseconds limit = std::chrono::hours(24 * 365));

 private:
  struct Job {
    SampleRequest request;
    AloneTask alone;  // set: not batched, runs by itself
    RequestCheck check;
    StepReport report;
    std::promise<Generated> done;
    std::chrono::steady_clock::time_point queued;
    bool finished = false;     // its outcome is set and its slot freed (by the worker thread only)
    bool passed_over = false;  // left out of a batch that had no memory for it: it waited already
  };
  void work();
  void run_batch(std::vector<std::shared_ptr<Job>>& batch);
  void run_alone_job(Job& job);
  /// Queues `job` under the in-flight limit and waits for its outcome.
  Generated enqueue(const std::shared_ptr<Job>& job);
  /// Sets a job's outcome (an error, or the result) once, and frees its in-flight slot.
  void finish(Job& job, std::exception_ptr error, Generated* result);
  void sweep_queue();
  // Counts one more request in flight (throws when full or draining); the caller holds mu_.
  void take_slot_locked();
  void release_slot();

  HostOptions opt_;
  std::unique_ptr<RunSampler> sampler_;
  std::optional<RequestMemory> memory_;
  int64_t memory_limit_ = 0;
  mutable std::mutex mu_;
  std::atomic<long> steps_computed_{0};
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Job>> queue_;
  int inflight_ = 0;
  bool draining_ = false, stop_ = false;
  std::thread worker_;
};

}  // namespace effort
