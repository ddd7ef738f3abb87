// The protocols registry and the CLI's `eval NAME` commands are one list: a protocol without its
// command, or a command the sweep and the report do not know, fails here.
#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "framework/eval/protocol_registry.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(ProtocolRegistry, EveryProtocolIsAnEvalCommandAndBack) {
  std::string out;
  ASSERT_EQ(test::run_cli("help", &out), 0) << out;
  std::set<std::string> commands, registered;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    std::istringstream row(line);
    std::string word, name;
    if (row >> word >> name && word == "eval" && name != "report") commands.insert(name);
  }
  for (const ProtocolInfo* p : protocols::all()) registered.insert(p->name);
  EXPECT_EQ(commands, registered);
  EXPECT_EQ(registered.size(), 8u);
}

}  // namespace
}  // namespace effort
