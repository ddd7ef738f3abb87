#pragma once
// One logging path: everything the project tells a user goes through here, to stderr, with the
// rank of the process once distributed training sets it.
#include <sstream>
#include <string>

namespace effort::log {

enum class Level { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

void set_level(Level level);
Level level();
/// Set by the distributed launcher; -1 (the default) prints no rank prefix.
void set_rank(int rank);
int rank();
void write(Level level, const std::string& message);

template <class... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}
template <class... Args>
void debug(const Args&... a) {
  if (level() <= Level::kDebug) write(Level::kDebug, concat(a...));
}
template <class... Args>
void info(const Args&... a) {
  if (level() <= Level::kInfo) write(Level::kInfo, concat(a...));
}
template <class... Args>
void warn(const Args&... a) {
  if (level() <= Level::kWarn) write(Level::kWarn, concat(a...));
}
template <class... Args>
void error(const Args&... a) {
  write(Level::kError, concat(a...));
}

}  // namespace effort::log
