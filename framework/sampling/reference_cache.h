#pragma once
// The effort term's reference motions, remembered (issue 23). A request that names some regions
// holds the others at the effort of its plain motion (the same prompt, seed, length and scale,
// nothing steered), and sampling that motion costs as much as the request itself. A studio user
// moving one slider asks for the same plain motion again and again, and has usually sampled it
// already: its measured effort is kept here, by everything that decides it.
#include <cstddef>
#include <list>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "framework/motion/effort_metrics.h"
#include "framework/motion/effort_request.h"

namespace effort {

/// The measured effort of plain motions (requests that steer nothing) of one run, least recently
/// used dropped first. Safe to share between threads.
class ReferenceCache {
 public:
  explicit ReferenceCache(size_t capacity = 256) : capacity_(capacity) {}
  /// `plain` must name nothing (steering.h's is_plain: the motion the term would hold toward).
  std::optional<EffortTable> find(const SampleRequest& plain);
  void put(const SampleRequest& plain, const EffortTable& measured);
  void clear();
  size_t size() const;

 private:
  static std::string key(const SampleRequest& r);
  size_t capacity_;
  mutable std::mutex mutex_;
  std::list<std::pair<std::string, EffortTable>> order_;  // most recently used first
  std::unordered_map<std::string, std::list<std::pair<std::string, EffortTable>>::iterator> index_;
};

}  // namespace effort
