// A command line read against a Schema: the flags an evaluation protocol declares are its only
// flags (a boolean a switch, the rest values), each read with its declared default and range.
#include <gtest/gtest.h>

#include "framework/core/command_args.h"
#include "framework/core/error.h"
#include "framework/eval/protocol_command.h"
#include "tests/test_support.h"

namespace effort {
namespace {

Schema options() {
  Schema s;
  required_flag(s, "run", "DIR: the trained run");
  s.integer("seeds", 3, 1, 100, "sampling seeds");
  number_flag(s, "scale", 1.5, "a scale");
  s.string("split", "test", "the split");
  optional_number(s, "effort-term", "the term's weight");
  s.boolean("json", false, "print the result");
  return s;
}

TEST(CommandArgs, ASchemaGivesTheFlagsTheirDefaultsAndRanges) {
  const Schema s = options();
  const Args a({"--run", "R", "--seeds=7", "--json", "sampling.steps=10"}, s, "eval x");
  EXPECT_EQ(a.require("run"), "R");
  EXPECT_EQ(a.integer("seeds"), 7);
  EXPECT_DOUBLE_EQ(a.number("scale"), 1.5);  // the declared default
  EXPECT_EQ(a.text("split"), "test");
  EXPECT_TRUE(a.has("json"));
  EXPECT_FALSE(a.has("effort-term"));
  EXPECT_TRUE(a.declares("effort-term"));
  EXPECT_FALSE(a.declares("frames"));
  EXPECT_EQ(a.positional(), std::vector<std::string>{"sampling.steps=10"});
  // A run narrows a declared range; the default stays the declared one.
  EXPECT_EQ(Args({"--seeds", "2"}, s, "eval x").integer("seeds", 1, 2), 2);
  EXPECT_EQ(test::error_of([&] { Args({}, s, "eval x").integer("seeds", 1, 2); }),
            "--seeds: 3 is outside the allowed range [1, 2]");
}

TEST(CommandArgs, BadFlagsAreErrorsNamingTheFlag) {
  const Schema s = options();
  EXPECT_EQ(test::error_of([&] {
              Args({"--seeds", "0"}, s, "eval x").integer("seeds");
            }),
            "--seeds: 0 is outside the allowed range [1, 100]");
  EXPECT_EQ(test::error_of([&] {
              Args({"--sedes", "2"}, s, "eval x");
            }),
            "eval x: unknown option --sedes, did you mean 'seeds'? (options: --effort-term, --run, --scale, --seeds, "
            "--split, --json)");
  EXPECT_EQ(test::error_of([&] { Args({"--json=1"}, s, "eval x"); }), "eval x: --json takes no value");
  EXPECT_EQ(test::error_of([&] { Args({"--run"}, s, "eval x"); }), "eval x: --run needs a value");
  EXPECT_EQ(test::error_of([&] { Args({}, s, "eval x").require("run"); }), "eval x: --run is required");
  EXPECT_NE(test::error_of([&] {
              Args({"--scale", "big"}, s, "eval x").number("scale");
            }).find("--scale"),
            std::string::npos);
  EXPECT_NE(test::error_of([&] {
              Args({"--seeds", "2.5"}, s, "eval x").integer("seeds");
            }).find("--seeds"),
            std::string::npos);
}

TEST(CommandArgs, AProtocolsUsageListsEveryFlagItDeclares) {
  ProtocolCommand c{"x", "one line", "  What it does.", options(), {}, "", 0};
  const std::string u = protocol_usage(c);
  EXPECT_EQ(u.rfind("effort eval x --run DIR [--seeds 3] [--scale 1.5] [--split test] [--effort-term X] [--json] "
                    "[sampling.KEY=VALUE ...]",
                    0),
            0u)
      << u;
  for (const char* line : {"  --run: DIR: the trained run", "  --seeds: sampling seeds [1, 100]", "  What it does."})
    EXPECT_NE(u.find(line), std::string::npos) << line << " in\n" << u;
}

}  // namespace
}  // namespace effort
