#include "framework/core/registration.h"

#include <vector>

#include "framework/core/error.h"
#include "framework/core/plugin_library.h"

namespace effort {

namespace {

/// Registrations held while a plugin library opens, and the library they belong to.
struct Pending {
  bool opening = false;
  std::vector<std::function<void()>> held;
  std::string library;
};
Pending& pending() {
  static Pending* p = new Pending;  // never destroyed: libraries register during static init
  return *p;
}

}  // namespace

bool at_load(const std::function<void()>& registration) {
  Pending& p = pending();
  if (p.opening)
    p.held.push_back(registration);
  else
    registration();
  return true;
}

const std::string& registering_library() { return pending().library; }

void hold_registrations() {
  pending().opening = true;
  pending().held.clear();
}

std::vector<std::function<void()>> held_registrations() {
  Pending& p = pending();
  p.opening = false;
  return std::move(p.held);
}

void run_registrations(const std::string& library, const std::vector<std::function<void()>>& registrations) {
  Pending& p = pending();
  p.library = library;
  try {
    for (const auto& r : registrations) r();
  } catch (const Error& e) {
    p.library.clear();
    throw Error(ErrorCode::kConfig, library, e.what());
  } catch (...) {
    p.library.clear();
    throw;
  }
  p.library.clear();
}

std::string registered_at(const std::string& file, int line) { return file + ":" + std::to_string(line); }

void duplicate_registration(const std::string& what, const std::string& name, const std::string& first,
                            const std::string& second) {
  throw Error(ErrorCode::kInternal, "",
              "duplicate " + what + " '" + name + "': registered at " + first + " and at " + second);
}

}  // namespace effort
