// Caption dropout draws: the configured rate, the same rows on every rank, new rows each step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "framework/core/seeding.h"
#include "framework/train/caption_dropout.h"

namespace effort {
namespace {

TEST(CaptionDropout, RateAndDeterminism) {
  for (double p : {0.0, 0.1, 0.5, 1.0}) {
    auto d = caption_drops(20000, p, 7);
    double rate = static_cast<double>(std::count(d.begin(), d.end(), true)) / 20000.0;
    // Four binomial standard deviations.
    EXPECT_NEAR(rate, p, 4 * std::sqrt(p * (1 - p) / 20000.0) + 1e-12) << p;
  }
  EXPECT_EQ(caption_drops(64, 0.3, mix_seed(11, 5)), caption_drops(64, 0.3, mix_seed(11, 5)));
  EXPECT_NE(caption_drops(64, 0.3, mix_seed(11, 5)), caption_drops(64, 0.3, mix_seed(11, 6)));
  // A shard of the batch is a slice of the same draw: the first rows do not depend on the size.
  auto whole = caption_drops(64, 0.3, 9), head = caption_drops(32, 0.3, 9);
  EXPECT_TRUE(std::equal(head.begin(), head.end(), whole.begin()));
  EXPECT_TRUE(caption_drops(0, 0.5, 1).empty());
}

}  // namespace
}  // namespace effort
