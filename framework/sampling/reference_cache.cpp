#include "framework/sampling/reference_cache.h"

#include <sstream>

namespace effort {

std::string ReferenceCache::key(const SampleRequest& r) {
  // Exact values (hex floats): two requests share a motion only if every input is the same.
  std::ostringstream k;
  k << std::hexfloat << r.prompt.size() << ':' << r.prompt << '|' << r.seed << '|' << r.frames << '|' << r.steps << '|'
    << r.guidance << '|' << r.effort_guidance;
  for (float e : r.effort.values()) k << '|' << e;
  return k.str();
}

std::optional<EffortTable> ReferenceCache::find(const SampleRequest& plain) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(key(plain));
  if (it == index_.end()) return std::nullopt;
  order_.splice(order_.begin(), order_, it->second);
  return it->second->second;
}

void ReferenceCache::put(const SampleRequest& plain, const EffortTable& measured) {
  if (capacity_ == 0) return;
  std::string k = key(plain);
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = index_.find(k);
  if (it != index_.end()) {
    it->second->second = measured;
    order_.splice(order_.begin(), order_, it->second);
    return;
  }
  order_.emplace_front(k, measured);
  index_[k] = order_.begin();
  if (order_.size() > capacity_) {
    index_.erase(order_.back().first);
    order_.pop_back();
  }
}

void ReferenceCache::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  order_.clear();
  index_.clear();
}

size_t ReferenceCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return order_.size();
}

}  // namespace effort
