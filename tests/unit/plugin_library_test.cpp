// The plugin loader's refusals that need no built library: a `plugins:` entry that is not a path,
// a path to nothing, a file that is no shared library, each an error naming the file and line
// (the SDK test, tests/sdk/, covers the refusals of real libraries).
#include <gtest/gtest.h>

#include <fstream>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/plugin_library.h"
#include "tests/test_support.h"

namespace effort {
namespace {

std::string load_error(const std::string& yaml, const test::TempDir& d) {
  const std::string path = d / "exp.yaml";
  std::ofstream(path) << yaml;
  try {
    Config::load(path);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kConfig) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << yaml;
  return "";
}

TEST(PluginLibrary, BadPluginsEntriesAreConfigErrorsNamingTheFileAndLine) {
  test::TempDir d;
  EXPECT_NE(load_error("name: x\nplugins: {a: b}\n", d).find("exp.yaml:2"), std::string::npos);
  EXPECT_NE(load_error("plugins: [[a, b]]\n", d).find("entries must be file paths"), std::string::npos);
  const std::string missing = load_error("plugins: [nothing/libmine.so]\n", d);
  EXPECT_NE(missing.find("exp.yaml:1"), std::string::npos) << missing;
  EXPECT_NE(missing.find(d / "nothing/libmine.so"), std::string::npos) << missing;  // relative to the file
  std::ofstream(d / "text.so") << "not a library";
  EXPECT_NE(load_error("plugins: [text.so]\n", d).find("cannot load plugin library"), std::string::npos);
  EXPECT_TRUE(loaded_plugin_libraries().empty());
}

TEST(PluginLibrary, TheDigestIsTheFilesSha256) {
  test::TempDir d;
  std::ofstream(d / "abc") << "abc";
  EXPECT_EQ(file_sha256(d / "abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace effort
