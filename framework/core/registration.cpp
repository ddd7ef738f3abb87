#include "framework/core/registration.h"

#include "framework/core/error.h"

namespace effort {

std::string registered_at(const std::string& file, int line) { return file + ":" + std::to_string(line); }

void duplicate_registration(const std::string& what, const std::string& name, const std::string& first,
                            const std::string& second) {
  throw Error(ErrorCode::kInternal, "",
              "duplicate " + what + " '" + name + "': registered at " + first + " and at " + second);
}

}  // namespace effort
