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

#ifdef EFFORT_BENCH_TABLE
TEST(BenchResults, TheTableHasTheLatestOfEachFigureAndLeavesOutWhatItIsTold) {
  test::TempDir d;
  const std::string path = d / "results.jsonl";
  setenv("EFFORT_BENCH_RESULTS", path.c_str(), 1);
  bench::record("a_bench", "step time", 0.5, "s", {{"batch", 16}});
  bench::record("a_bench", "step time", 0.25, "s", {{"batch", 16}});  // measured again: this one counts
  bench::record("a_bench", "step time", 2.0, "s", {{"batch", 64}});
  bench::record("a_bench", "phase time of one request", 0.125, "s", {{"phase", "decode"}});
  bench::record("b_bench", "ratio", 1.5, "ratio");
  unsetenv("EFFORT_BENCH_RESULTS");
  auto table = [&](const std::string& args) {
    std::string out;
    EXPECT_EQ(test::run_command(std::string(EFFORT_BENCH_TABLE) + " " + path + " " + args, &out), 0) << out;
    return out;
  };
  const std::string all = table("");
  EXPECT_NE(all.find("| a_bench | step time | batch=16 | 0.2500 s |"), std::string::npos) << all;
  EXPECT_EQ(all.find("0.5000 s"), std::string::npos) << "an older value of the same figure: " << all;
  EXPECT_NE(all.find("| a_bench | step time | batch=64 | 2.000 s |"), std::string::npos) << all;
  EXPECT_NE(all.find("phase time"), std::string::npos) << all;
  const std::string some = table("--except phase --bench a_bench");
  EXPECT_EQ(some.find("phase time"), std::string::npos) << some;
  EXPECT_EQ(some.find("b_bench"), std::string::npos) << some;
  EXPECT_NE(some.find("batch=64"), std::string::npos) << some;
  std::string bad;
  EXPECT_NE(test::run_command(std::string(EFFORT_BENCH_TABLE) + " " + path + " --sort value", &bad), 0);
  EXPECT_NE(bad.find("unknown option"), std::string::npos) << bad;
}
#endif

}  // namespace
}  // namespace effort
