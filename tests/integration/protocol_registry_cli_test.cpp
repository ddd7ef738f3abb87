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

TEST(ProtocolRegistry, EveryCommandsFlagsAreItsDeclaredOptions) {
  // The generic `eval NAME` reads each flag against the protocol's schema: its usage lists every
  // declared flag, and a value out of the declared range is refused naming the flag and the range.
  std::string out;
  ASSERT_EQ(test::run_cli("help eval selectivity-reference", &out), 0) << out;
  for (const char* flag :
       {"--out OUT", "[--per-content 3]", "[--frames 120]", "[--json]", "--per-content: clips per content [1, 1000]"})
    EXPECT_NE(out.find(flag), std::string::npos) << flag << " in\n" << out;
  test::TempDir d;
  EXPECT_NE(test::run_cli("eval selectivity-reference --out " + d.path() + " --per-content 0", &out), 0);
  EXPECT_NE(out.find("--per-content: 0 is outside the allowed range [1, 1000]"), std::string::npos) << out;
  EXPECT_NE(test::run_cli("eval modulation --run x --out y --seed 2", &out), 0);
  EXPECT_NE(out.find("unknown option --seed"), std::string::npos) << out;
}

}  // namespace
}  // namespace effort
