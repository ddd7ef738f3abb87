#include "framework/core/fault_point.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string>

namespace effort {

void fault_point(const char* name) {
  // Read at every point (they are rare: a checkpoint, a batch of clips, a record), so that a test
  // may arm one in a forked child.
  const char* armed = std::getenv("EFFORT_FAULT");
  if (!armed) return;
  const std::string spec = armed;
  const size_t at = spec.find('@');
  if (spec.compare(0, at, name) != 0 || std::strlen(name) != (at == std::string::npos ? spec.size() : at)) return;
  static std::atomic<long> reached{0};
  const long nth = at == std::string::npos ? 1 : std::atol(spec.c_str() + at + 1);
  if (++reached >= nth) ::kill(::getpid(), SIGKILL);
}

}  // namespace effort
