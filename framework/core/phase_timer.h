#pragma once
// Wall time per named phase, summed over calls, for profiles that must add up (issue 23: a
// table of where a sampling request or a training step goes, each figure timed directly, so
// none can come out negative as medians subtracted from medians did). Off by default: a scope
// then costs one relaxed load.
#include <string>
#include <vector>

namespace effort::phases {

/// Starts (or stops) recording; recorded totals stay until reset().
void enable(bool on);
bool enabled();
void reset();

/// Times its own lifetime into the phase `name` (a string literal: kept by pointer). Scopes may
/// nest; each phase's total counts its own scope's time, children included.
class Scope {
 public:
  explicit Scope(const char* name);
  ~Scope();
  Scope(const Scope&) = delete;
  Scope& operator=(const Scope&) = delete;

 private:
  const char* name_;
  long long start_ns_;
};

/// Adds `seconds` to the phase `name` as one call (an interval timed elsewhere, such as between
/// two autograd hooks); nothing while disabled.
void add(const std::string& name, double seconds);

/// A steady clock in seconds, for intervals passed to add().
double now_seconds();

struct Total {
  std::string name;
  double seconds = 0;
  long calls = 0;
};
/// The phases recorded since the last reset, in the order each was first seen.
std::vector<Total> totals();

}  // namespace effort::phases
