#pragma once
// Self-registration, the one mechanism: plugins (EFFORT_REGISTER), evaluation protocols
// (EFFORT_PROTOCOL), experiment sections (EFFORT_EXPERIMENT_SECTION) and CLI commands
// (EFFORT_COMMAND) each register with one line next to their definition, through EFFORT_AT_LOAD,
// and a name registered twice is one error that names both places.
#include <functional>
#include <string>

namespace effort {

/// Runs `registration` now, or, while a plugin library is being opened (plugin_library.h),
/// keeps it until the library's versions have been checked; returns true.
bool at_load(const std::function<void()>& registration);

/// The plugin library whose registrations are running ("" for the program's own).
const std::string& registering_library();

/// "file:line" of a registration.
std::string registered_at(const std::string& file, int line);

/// Throws the duplicate-name error (kInternal: two registrations in one program are the build's
/// fault): `what` says the kind ("conditioning plugin", "evaluation protocol", ...).
[[noreturn]] void duplicate_registration(const std::string& what, const std::string& name, const std::string& first,
                                         const std::string& second);

}  // namespace effort

#define EFFORT_CONCAT_INNER(a, b) a##b
#define EFFORT_CONCAT(a, b) EFFORT_CONCAT_INNER(a, b)
/// Evaluates the registration EXPR once, when the program (or the library holding it) loads.
#define EFFORT_AT_LOAD(EXPR) \
  static const bool EFFORT_CONCAT(effort_registered_, __LINE__) = ::effort::at_load([] { (void)(EXPR); })
