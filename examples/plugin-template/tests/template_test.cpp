// The template's own tests: its library loads through effort's loader, its plugins register from
// it, and each keeps its kind's contract (effort's conformance kit).
// Usage: template_tests LIBRARY (ctest gives the built libeffort_template.so).
#include <gtest/gtest.h>
#include <cstdio>
#include <string>

#include "framework/core/plugin_library.h"
#include "framework/core/registry.h"
#include "framework/model/conditions.h"
#include "framework/plugin_testing/gtest_kit.h"

namespace {

std::string g_library;

TEST(Template, ItsPluginsRegisterFromItsLibrary) {
  const effort::PluginLibrary& lib = effort::load_plugin_library(g_library, "template_tests");
  EXPECT_EQ(lib.registrations, 2);
  EXPECT_EQ(lib.digest.size(), 64u);
  const effort::PluginInfo* c = effort::Registry<effort::Conditioning>::instance().find("gated_global");
  const effort::PluginInfo* s = effort::Registry<effort::SubLayer>::instance().find("gated_feed_forward");
  ASSERT_TRUE(c && s);
  EXPECT_EQ(c->library, lib.path);
  EXPECT_EQ(s->library, lib.path);
}

// The conformance kit: schema, shapes, padding, rows, seed, gradients, save/load and inference.
TEST(Template, ItsPluginsKeepTheirKindsContract) {
  effort::load_plugin_library(g_library, "template_tests");
  EFFORT_EXPECT_CONTRACT("conditioning", "gated_global");
  EFFORT_EXPECT_CONTRACT("denoiser", "gated_feed_forward");
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  if (argc < 2) {
    std::fprintf(stderr, "usage: template_tests LIBRARY\n");
    return 2;
  }
  g_library = argv[1];
  return RUN_ALL_TESTS();
}
