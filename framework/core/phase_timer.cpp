#include "framework/core/phase_timer.h"

#include <atomic>
#include <chrono>
#include <mutex>

namespace effort::phases {
namespace {

std::atomic<bool> g_on{false};
std::mutex g_mutex;
std::vector<Total> g_totals;  // few phases: a linear search is cheaper than a map's allocation

long long now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void enable(bool on) { g_on.store(on, std::memory_order_relaxed); }
bool enabled() { return g_on.load(std::memory_order_relaxed); }

void reset() {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_totals.clear();
}

Scope::Scope(const char* name) : name_(enabled() ? name : nullptr), start_ns_(name_ ? now_ns() : 0) {}

Scope::~Scope() {
  if (name_) add(name_, static_cast<double>(now_ns() - start_ns_) * 1e-9);
}

void add(const std::string& name, double seconds) {
  if (!enabled()) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  for (Total& t : g_totals)
    if (t.name == name) {
      t.seconds += seconds;
      ++t.calls;
      return;
    }
  g_totals.push_back({name, seconds, 1});
}

double now_seconds() { return static_cast<double>(now_ns()) * 1e-9; }

std::vector<Total> totals() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_totals;
}

}  // namespace effort::phases
