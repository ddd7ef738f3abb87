#pragma once
// The conformance kit in a GoogleTest: one line per plugin of a plugin library's tests,
//   TEST(MyPlugins, KeepTheirContract) { EFFORT_EXPECT_CONTRACT("conditioning", "gated_global"); }
// fails with each broken promise's check and message.
#include <gtest/gtest.h>

#include "framework/plugin_testing/plugin_kit.h"

#define EFFORT_EXPECT_CONTRACT(KIND, NAME)                                                   \
  do {                                                                                       \
    const auto effort_failures = ::effort::check_plugin_contract(KIND, NAME);                \
    EXPECT_TRUE(effort_failures.empty()) << ::effort::describe(KIND, NAME, effort_failures); \
  } while (0)
