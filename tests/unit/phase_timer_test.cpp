// The phase timer: off by default, nested scopes each counting their own time, and totals that
// a profile can add up.
#include "framework/core/phase_timer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace effort {
namespace {

void busy(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(seconds)); }

TEST(PhaseTimer, RecordsNestedScopesOnlyWhileEnabled) {
  phases::enable(false);
  phases::reset();
  { phases::Scope off("never"); }
  EXPECT_TRUE(phases::totals().empty());
  phases::enable(true);
  for (int i = 0; i < 3; ++i) {
    phases::Scope outer("outer");
    busy(0.01);
    phases::Scope inner("inner");
    busy(0.02);
  }
  phases::enable(false);
  { phases::Scope after("after"); }
  auto t = phases::totals();
  ASSERT_EQ(t.size(), 2u);
  // First seen first: the inner scope ends (and is recorded) before the outer one.
  EXPECT_EQ(t[0].name, "inner");
  EXPECT_EQ(t[1].name, "outer");
  EXPECT_EQ(t[0].calls, 3);
  EXPECT_EQ(t[1].calls, 3);
  // Sleeps last at least as long as asked; the outer phase includes the inner one.
  EXPECT_GE(t[0].seconds, 0.06);
  EXPECT_GE(t[1].seconds, 0.09);
  EXPECT_GE(t[1].seconds, t[0].seconds + 0.03);
  EXPECT_LT(t[1].seconds, 5.0);
  phases::reset();
  EXPECT_TRUE(phases::totals().empty());
}

}  // namespace
}  // namespace effort
