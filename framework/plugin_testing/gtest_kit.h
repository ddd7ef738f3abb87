#pragma once
// The conformance kit in a GoogleTest: one line per plugin of a plugin library's tests,
//   TEST(MyPlugins, KeepTheirContract) { EFFORT_EXPECT_CONTRACT("conditioning", "gated_global"); }
// fails with each broken promise's check and message; settings after the name ("text.weights=F")
// change the config the plugin is built from.
#include <gtest/gtest.h>

#include "framework/plugin_testing/plugin_kit.h"

#define EFFORT_EXPECT_CONTRACT(KIND, NAME, ...)                                                                      \
  do {                                                                                                               \
    const auto effort_failures = ::effort::check_plugin_contract(KIND, NAME, std::vector<std::string>{__VA_ARGS__}); \
    EXPECT_TRUE(effort_failures.empty()) << ::effort::describe(KIND, NAME, effort_failures);                         \
  } while (0)
