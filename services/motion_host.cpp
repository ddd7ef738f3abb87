#include "services/motion_host.h"

#include <unistd.h>

#include "framework/core/log.h"
#include "framework/motion/skeleton.h"
#include "framework/motion/speed_augment.h"

namespace effort {

using Clock = std::chrono::steady_clock;

MotionHost::MotionHost(const std::string& run_dir, HostOptions options)
    : opt_(options), sampler_(std::make_unique<RunSampler>(run_dir)) {
  if (opt_.max_batch < 1 || opt_.max_inflight < 1 || !(opt_.max_queue_delay_ms >= 0) || !(opt_.max_memory_mb >= 0))
    throw Error(ErrorCode::kInvalidArgument, "serve",
                "--max-batch and --max-inflight must be >= 1, --max-queue-delay-ms and --max-memory >= 0");
  const auto t0 = Clock::now();
  memory_ = RequestMemory::measure(*sampler_);
  memory_limit_ = opt_.max_memory_mb > 0 ? static_cast<int64_t>(opt_.max_memory_mb * 1e6)
                                         : static_cast<int64_t>(sysconf(_SC_PHYS_PAGES)) * sysconf(_SC_PAGESIZE) / 2;
  const auto per = [&](const RequestMemory::Line& l) {
    return megabytes(static_cast<int64_t>(l.fixed)) + " + " + std::to_string(static_cast<int>(l.per_frame / 1e3)) +
           " kB per frame";
  };
  log::info(
      "request memory (measured in ", std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count(),
      " ms): ", per(memory_->plain()), ", under the effort term ", per(memory_->term()), "; a batch takes at most ",
      megabytes(memory_limit_), opt_.max_memory_mb > 0 ? " (--max-memory)" : " (half this machine's memory)");
  worker_ = std::thread([this] { work(); });
}

MotionHost::~MotionHost() {
  {
    std::lock_guard<std::mutex> l(mu_);
    draining_ = stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

bool MotionHost::drain(std::chrono::milliseconds limit) {
  std::unique_lock<std::mutex> l(mu_);
  draining_ = true;
  cv_.notify_all();
  return cv_.wait_for(l, limit, [this] { return inflight_ == 0; });
}

EffortTable MotionHost::effort_of(const Joints& joints, double fps) const {
  const Grouping& g = sampler_->regions();
  return compute_effort(fps == kEffortFps ? joints : resample(joints, fps, kEffortFps), g, kEffortFps);
}

void MotionHost::check_memory(const SampleRequest& r) const {
  const int64_t need = memory_->bytes(r);
  if (need > memory_limit_)
    throw Error(ErrorCode::kResourceExhausted, "frames",
                "this request needs about " + megabytes(need) + " (" + std::to_string(r.frames) + " frames" +
                    (RequestMemory::uses_term(r) ? ", under the effort term" : "") + "), over the server's " +
                    megabytes(memory_limit_) + " per batch (serve --max-memory); ask for fewer frames" +
                    (RequestMemory::uses_term(r) ? " or a lower effort_term (0: none)" : ""));
}

Generated MotionHost::generate(const SampleRequest& r, const RequestCheck& check, const StepReport& report) {
  check_memory(r);
  auto job = std::make_shared<Job>();
  job->request = r;
  job->check = check;
  job->report = report;
  return enqueue(job);
}

Generated MotionHost::run_alone(AloneTask task, const RequestCheck& check, const StepReport& report) {
  auto job = std::make_shared<Job>();
  job->alone = std::move(task);
  job->check = check;
  job->report = report;
  return enqueue(job);
}

void MotionHost::take_slot_locked() {
  if (draining_) throw Error(ErrorCode::kUnavailable, "serve", "the server is shutting down");
  if (inflight_ >= opt_.max_inflight)
    throw Error(ErrorCode::kResourceExhausted, "serve",
                std::to_string(inflight_) + " requests in flight, the limit is " + std::to_string(opt_.max_inflight) +
                    "; retry later");
  ++inflight_;
}

void MotionHost::release_slot() {
  {
    std::lock_guard<std::mutex> l(mu_);
    --inflight_;
  }
  cv_.notify_all();
}

int MotionHost::inflight() const {
  std::lock_guard<std::mutex> l(mu_);
  return inflight_;
}

size_t MotionHost::queued() const {
  std::lock_guard<std::mutex> l(mu_);
  return queue_.size();
}

MotionHost::Slot MotionHost::hold_slot() {
  std::lock_guard<std::mutex> l(mu_);
  take_slot_locked();
  return Slot(*this);
}

MotionHost::Slot::~Slot() {
  if (host_) host_->release_slot();
}

Generated MotionHost::enqueue(const std::shared_ptr<Job>& job) {
  job->queued = Clock::now();
  auto done = job->done.get_future();
  {
    std::lock_guard<std::mutex> l(mu_);
    take_slot_locked();
    queue_.push_back(job);
  }
  cv_.notify_all();
  return done.get();
}

void MotionHost::work() {
  while (true) {
    std::vector<std::shared_ptr<Job>> batch;
    {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait(l, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;
      if (queue_.front()->alone) {
        std::shared_ptr<Job> job = queue_.front();
        queue_.pop_front();
        l.unlock();
        run_alone_job(*job);
        continue;
      }
      // The first request waits at most the queue delay for others to join it (one left out of
      // a batch that had no memory for it has waited already).
      const bool waited = queue_.front()->passed_over;
      const auto until =
          queue_.front()->queued + std::chrono::microseconds(static_cast<long>(opt_.max_queue_delay_ms * 1000));
      const SampleRequest head = queue_.front()->request;
      auto count = [&] {
        int n = 0;
        for (const auto& j : queue_) n += !j->alone && RunSampler::same_batch(j->request, head) ? 1 : 0;
        return n;
      };
      while (!stop_ && !waited && count() < opt_.max_batch && Clock::now() < until) cv_.wait_until(l, until);
      // The batch takes requests in their order as long as its memory stays under the limit
      // (each one alone is, checked when it came): the others wait for the next batch.
      int64_t memory = 0;
      for (auto it = queue_.begin(); it != queue_.end() && static_cast<int>(batch.size()) < opt_.max_batch;) {
        const bool joins = !(*it)->alone && RunSampler::same_batch((*it)->request, head);
        const int64_t need = joins ? memory_->bytes((*it)->request) : 0;
        if (joins && (batch.empty() || memory + need <= memory_limit_)) {
          memory += need;
          batch.push_back(*it);
          it = queue_.erase(it);
        } else {
          if (joins) (*it)->passed_over = true;
          ++it;
        }
      }
    }
    run_batch(batch);
  }
}

void MotionHost::finish(Job& job, std::exception_ptr error, Generated* result) {
  if (job.finished) return;
  job.finished = true;
  // The slot is free before the caller hears back, so that its next request finds it free.
  release_slot();
  if (error)
    job.done.set_exception(error);
  else
    job.done.set_value(std::move(*result));
}

void MotionHost::sweep_queue() {
  // Requests given up on while they wait behind a running batch leave the queue (and free
  // their slot) at once, not when the batch ends.
  std::vector<std::pair<std::shared_ptr<Job>, ErrorCode>> gone;
  {
    std::lock_guard<std::mutex> l(mu_);
    for (auto it = queue_.begin(); it != queue_.end();) {
      auto stop = (*it)->check ? (*it)->check() : std::nullopt;
      if (stop) {
        gone.push_back({*it, *stop});
        it = queue_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (auto& [job, code] : gone)
    finish(*job, std::make_exception_ptr(Error(code, "serve", "stopped while queued")), nullptr);
}

void MotionHost::run_alone_job(Job& job) {
  std::optional<ErrorCode> stopped;
  int at = 0;
  try {
    if ((stopped = job.check ? job.check() : std::nullopt)) throw Error(*stopped, "serve", "stopped while queued");
    const auto t0 = Clock::now();
    Generated g;
    g.result = job.alone(*sampler_, [&](int step, int steps) {
      at = step;
      ++steps_computed_;
      if (job.report) job.report(step, steps);
      stopped = job.check ? job.check() : std::nullopt;
      sweep_queue();
      return !stopped;
    });
    g.compute_s = std::chrono::duration<double>(Clock::now() - t0).count();
    g.queue_s = std::chrono::duration<double>(t0 - job.queued).count();
    finish(job, nullptr, &g);
  } catch (...) {
    // A task its check stopped ends with the check's code (a deadline or a cancellation), as a
    // stopped request of a batch does.
    if (stopped && at > 0)
      finish(job, std::make_exception_ptr(Error(*stopped, "serve", "stopped after DDIM step " + std::to_string(at))),
             nullptr);
    else
      finish(job, std::current_exception(), nullptr);
  }
}

void MotionHost::run_batch(std::vector<std::shared_ptr<Job>>& jobs) {
  std::vector<std::shared_ptr<Job>> live;
  try {
    // A request given up on while it queued is not sampled at all.
    for (auto& j : jobs) {
      auto stop = j->check ? j->check() : std::nullopt;
      if (stop)
        finish(*j, std::make_exception_ptr(Error(*stop, "serve", "stopped while queued")), nullptr);
      else
        live.push_back(j);
    }
    if (live.empty()) return;
    std::vector<SampleRequest> requests;
    for (auto& j : live) requests.push_back(j->request);
    const auto t0 = Clock::now();
    auto results = sampler_->generate_batch(requests, [&](int step, int steps, const std::vector<size_t>& active) {
      std::vector<bool> keep;
      steps_computed_ += static_cast<long>(active.size());
      for (size_t i : active) {
        if (live[i]->report) live[i]->report(step, steps);
        auto stop = live[i]->check ? live[i]->check() : std::nullopt;
        // A stopped request is answered now and its slot freed; the batch goes on without it.
        if (stop)
          finish(*live[i],
                 std::make_exception_ptr(Error(*stop, "serve", "stopped after DDIM step " + std::to_string(step))),
                 nullptr);
        keep.push_back(!stop);
      }
      sweep_queue();
      return keep;
    });
    const double compute = std::chrono::duration<double>(Clock::now() - t0).count();
    for (size_t i = 0; i < live.size(); ++i) {
      if (!results[i]) continue;  // answered when it stopped
      Generated g;
      g.result = std::move(*results[i]);
      g.compute_s = compute;
      g.queue_s = std::chrono::duration<double>(t0 - live[i]->queued).count();
      g.batch_size = static_cast<int>(live.size());
      finish(*live[i], nullptr, &g);
    }
  } catch (...) {
    for (auto& j : jobs) finish(*j, std::current_exception(), nullptr);
  }
}

}  // namespace effort
