#include "framework/core/shared_data.h"

#include <cstdlib>

namespace effort {

std::string shared_data_dir() {
  if (const char* env = std::getenv("EFFORT_SHARED"); env && *env) return env;
#ifdef EFFORT_SHARED_DIR
  return EFFORT_SHARED_DIR;
#else
  return "../shared";
#endif
}

}  // namespace effort
