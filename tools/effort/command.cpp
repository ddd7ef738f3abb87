#include "tools/effort/command.h"

#include <cstdlib>
#include <iterator>
#include <vector>

#include "framework/core/error.h"
#include "framework/core/strings.h"

namespace effort::cli {

namespace {
std::map<std::string, Command>& table() {
  static std::map<std::string, Command> t;
  return t;
}
}  // namespace

bool add_command(Command c, const char* file, int line) {
  static std::map<std::string, std::string> where;
  const std::string here = registered_at(file, line);
  if (auto it = where.find(c.name); it != where.end()) duplicate_registration("command", c.name, it->second, here);
  where[c.name] = here;
  table()[c.name] = std::move(c);
  return true;
}

const std::map<std::string, Command>& commands() { return table(); }

}  // namespace effort::cli
