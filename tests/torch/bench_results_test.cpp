// The benches' results file: each figure is one JSON line with what it ran on, in the shape of
// tests/schemas/bench_result.schema.json, appended (never overwritten).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "bench/bench_results.h"
#include "framework/core/file_io.h"
#include "tests/json_schema.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(BenchResults, EachFigureIsOneLineWithItsMachineAndCommit) {
  test::TempDir d;
  const std::string path = d / "out/results.jsonl";
  setenv("EFFORT_BENCH_RESULTS", path.c_str(), 1);
  bench::record("a_bench", "step time", 0.25, "s", {{"batch", 16}});
  bench::record("a_bench", "ratio", std::nan(""), "ratio");  // an undefined figure is null, not "nan"
  unsetenv("EFFORT_BENCH_RESULTS");
  EXPECT_EQ(test::file_schema_violation(path, "bench_result"), "");
  const std::string text = read_file(path);
  ASSERT_EQ(std::count(text.begin(), text.end(), '\n'), 2) << text;
  const Json first = parse_json(text.substr(0, text.find('\n')), path);
  EXPECT_EQ(first["value"].get<double>(), 0.25);
  EXPECT_EQ(first["params"]["batch"], 16);
  EXPECT_GE(first["machine"]["cores"].get<int>(), 1);
  // Run in a git checkout, the commit is named (7 or more hex digits, -dirty for uncommitted changes).
  const std::string commit = first["machine"]["commit"].get<std::string>();
  if (std::system(("git -C '" + std::string(EFFORT_SOURCE_DIR) + "' rev-parse HEAD > /dev/null 2>&1").c_str()) == 0) {
    EXPECT_GE(commit.find_first_not_of("0123456789abcdef"), 7u) << commit;
  }
  EXPECT_TRUE(parse_json(text.substr(text.find('\n') + 1), path)["value"].is_null());
}

}  // namespace
}  // namespace effort
