#include "framework/core/log.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace effort::log {
namespace {

Level initial_level() {
  const char* env = std::getenv("EFFORT_LOG_LEVEL");
  if (!env) return Level::kInfo;
  if (!std::strcmp(env, "debug")) return Level::kDebug;
  if (!std::strcmp(env, "warn")) return Level::kWarn;
  if (!std::strcmp(env, "error")) return Level::kError;
  return Level::kInfo;
}

Level g_level = initial_level();
int g_rank = -1;
std::mutex g_mutex;

}  // namespace

void set_level(Level l) { g_level = l; }
Level level() { return g_level; }
void set_rank(int r) { g_rank = r; }
int rank() { return g_rank; }

void write(Level l, const std::string& message) {
  static const char* names[] = {"debug", "info", "warn", "error"};
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_rank >= 0)
    std::fprintf(stderr, "[effort %s rank %d] %s\n", names[static_cast<int>(l)], g_rank, message.c_str());
  else
    std::fprintf(stderr, "[effort %s] %s\n", names[static_cast<int>(l)], message.c_str());
  std::fflush(stderr);
}

}  // namespace effort::log
