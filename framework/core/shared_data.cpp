#include "framework/core/shared_data.h"

#include <cstdlib>
#include <filesystem>

#include "framework/core/subprocess.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

fs::path program_dir() {
  try {
    return fs::path(current_executable()).parent_path();
  } catch (...) {
    return {};
  }
}

}  // namespace

std::string shared_data_dir() {
  if (const char* env = std::getenv("EFFORT_SHARED"); env && *env) return env;
  std::error_code ec;
  // The nearest folder above the program that holds shared/data: the checkout's sibling for a
  // build folder at any depth inside it (CHECKOUT/build/effort, CHECKOUT/build/release/effort).
  for (fs::path p = program_dir(); !p.empty(); p = p.parent_path()) {
    if (fs::is_directory(p / "shared" / "data", ec)) return (p / "shared").lexically_normal().string();
    if (p == p.parent_path()) break;
  }
  return "../shared";
}

std::string program_resource_dir(const std::string& name) {
  std::error_code ec;
  const fs::path dir = program_dir();
  if (dir.empty()) return "";
  for (const fs::path& p : {dir / name, dir.parent_path() / "share" / "effort" / name})
    if (fs::is_directory(p, ec)) return p.lexically_normal().string();
  return "";
}

}  // namespace effort
