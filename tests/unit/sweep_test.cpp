#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/sweep/sweep.h"
#include "tests/test_support.h"

namespace effort {
namespace {

TEST(Sweep, GridIsTheCartesianProductMinusExclusions) {
  Config c = Config::parse(
      "name: abl\ndata: {type: humanml3d}\nsweep:\n  mode: grid\n  params:\n    data.split: [train, val]\n"
      "    data.min_frames: [40, 60, 80]\n  exclude:\n    - {data.split: val, data.min_frames: 80}\n");
  auto runs = expand_sweep(c);
  ASSERT_EQ(runs.size(), 5u);
  EXPECT_EQ(runs[0].overrides_text(), "data.split=train data.min_frames=40");
  EXPECT_EQ(runs[4].overrides_text(), "data.split=val data.min_frames=60");
  EXPECT_EQ(runs[4].config.at("data.min_frames").as<int>(), 60);
  EXPECT_FALSE(runs[0].config.has("sweep"));
  EXPECT_EQ(runs[0].name, "abl-0_split=train_min_frames=40");
}

TEST(Sweep, ZipPairsValuesAndListNamesRuns) {
  Config z = Config::parse(
      "data: {type: humanml3d}\nsweep: {mode: zip, params: {data.split: [train, val], data.min_frames: [40, 50]}}\n");
  auto runs = expand_sweep(z);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[1].overrides_text(), "data.split=val data.min_frames=50");
  Config l = Config::parse(
      "data: {type: humanml3d}\nsweep:\n  mode: list\n  runs:\n    - {name: a, set: {data.split: val}}\n    - {name: "
      "b, set: {data.limit: 3}}\n");
  auto lr = expand_sweep(l);
  ASSERT_EQ(lr.size(), 2u);
  EXPECT_EQ(lr[0].name, "a");
  EXPECT_EQ(lr[1].config.at("data.limit").as<int>(), 3);
}

TEST(Sweep, SeedsCrossEveryPoint) {
  Config l = Config::parse(
      "data: {type: humanml3d}\nsweep:\n  mode: list\n  runs:\n    - {name: a, set: {data.split: val}}\n    - {name: "
      "b, set: {data.limit: 3}}\n  seeds: [1, 2, 3]\n");
  auto runs = expand_sweep(l);
  ASSERT_EQ(runs.size(), 6u);
  EXPECT_EQ(runs[0].name, "a-seed1");
  EXPECT_EQ(runs[5].name, "b-seed3");
  EXPECT_EQ(runs[4].config.at("seed").as<int>(), 2);
  EXPECT_EQ(runs[4].config.at("data.limit").as<int>(), 3);
  EXPECT_EQ(runs[2].overrides_text(), "data.split=val seed=3");
  // Grid points without names take the seed into their generated names.
  auto grid = expand_sweep(
      Config::parse("name: g\ndata: {type: humanml3d}\nsweep: {params: {data.split: [train]}, seeds: [4, 5]}\n"));
  ASSERT_EQ(grid.size(), 2u);
  EXPECT_EQ(grid[1].name, "g-1_split=train_seed=5");
  // Seeds alone train the experiment itself once per seed, named after it.
  auto alone = expand_sweep(Config::parse("name: stemmed\ndata: {type: humanml3d}\nsweep: {seeds: [1, 2]}\n"));
  ASSERT_EQ(alone.size(), 2u);
  EXPECT_EQ(alone[0].name, "stemmed-seed1");
  EXPECT_EQ(alone[1].overrides_text(), "seed=2");
  EXPECT_EQ(alone[1].config.at("seed").as<int>(), 2);
  // A grid that names no params is still an error, seeds or not.
  EXPECT_NE(test::error_of([] {
              expand_sweep(Config::parse("data: {type: humanml3d}\nsweep: {mode: grid, seeds: [1]}"));
            }).find("sweep.params"),
            std::string::npos);
  // Bad seed lists are errors naming the entry.
  EXPECT_NE(
      test::error_of([] {
        expand_sweep(Config::parse("data: {type: humanml3d}\nsweep: {params: {data.split: [train]}, seeds: [1, 1]}"));
      }).find("sweep.seeds.1"),
      std::string::npos);
  EXPECT_NE(
      test::error_of([] {
        expand_sweep(Config::parse("data: {type: humanml3d}\nsweep: {params: {data.split: [train]}, seeds: [x]}"));
      }).find("non-negative integer"),
      std::string::npos);
  EXPECT_THROW(expand_sweep(Config::parse("data: {type: humanml3d}\nsweep: {params: {data.split: [train]}, seeds: 3}")),
               Error);
}

TEST(Sweep, EveryPointIsValidatedBeforeAnyRun) {
  Config c = Config::parse(
      "data: {type: humanml3d}\nsweep: {mode: grid, params: {data.split: [train, bogus, worse]}}\n", "s.yaml");
  std::string m = test::error_of([&] { expand_sweep(c); });
  EXPECT_NE(m.find("2 errors"), std::string::npos) << m;
  EXPECT_NE(m.find("'bogus' is not one of"), std::string::npos) << m;
  EXPECT_NE(m.find("'worse' is not one of"), std::string::npos) << m;
}

TEST(Sweep, MalformedBlocksAreReported) {
  EXPECT_THROW(expand_sweep(Config::parse("sweep: {mode: grd, params: {a: [1]}}")), Error);
  EXPECT_THROW(expand_sweep(Config::parse("sweep: {mode: zip, params: {a: [1, 2], b: [1]}}")), Error);
  EXPECT_THROW(expand_sweep(Config::parse("sweep: {mode: grid, params: {a: 3}}")), Error);
  EXPECT_THROW(expand_sweep(Config::parse("sweep: {mode: list}")), Error);
  EXPECT_EQ(expand_sweep(Config::parse("name: one")).size(), 1u);
}

}  // namespace
}  // namespace effort
