// Every parser of outside input, fed thousands of bounded mutations of a valid input: each ends
// with a result or an effort::Error within a bound, never another exception, a crash or a hang
// (the sanitizer build runs these too). The services' parsers (HTTP JSON, proto) are fuzzed in
// tests/grpc/request_fuzz_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/motion/bvh.h"
#include "framework/motion/npy.h"
#include "tests/experiment_yaml_fuzz.h"
#include "tests/test_support.h"

namespace effort {
namespace {

constexpr int kMutations = 3000;

/// The first `frames` frames of a real Bandai Namco clip: the real hierarchy, a small body.
std::string short_bvh(int frames) {
  const std::string full = read_file(test::samples() + "/dataset-1_walk_tired_001.bvh");
  const size_t motion = full.find("MOTION");
  const size_t data = full.find('\n', full.find("Frame Time")) + 1;
  std::istringstream rest(full.substr(data));
  std::string out = full.substr(0, motion) + "MOTION\nFrames: " + std::to_string(frames) + "\n" +
                    full.substr(full.find("Frame Time"), data - full.find("Frame Time"));
  std::string line;
  for (int i = 0; i < frames && std::getline(rest, line); ++i) out += line + "\n";
  return out;
}

TEST(ParserFuzz, Bvh) {
  const std::string valid = short_bvh(12);
  ASSERT_EQ(parse_bvh(valid, "walk.bvh").frames, 12);
  test::fuzz("bvh", valid, kMutations, [](const std::string& text) {
    Bvh b = parse_bvh(text, "fuzz.bvh");
    Joints j = b.forward_kinematics();
    ASSERT_EQ(j.frames, b.frames);
  });
}

TEST(ParserFuzz, Npy) {
  NdArray a;
  a.shape = {6, 22, 3};
  for (size_t i = 0; i < 6 * 22 * 3; ++i) a.data.push_back(std::sin(0.1 * static_cast<double>(i)));
  for (auto dtype : {NpyDtype::kFloat32, NpyDtype::kFloat64}) {
    test::fuzz(dtype == NpyDtype::kFloat32 ? "npy f4" : "npy f8", serialize_npy(a, dtype), kMutations,
               [](const std::string& bytes) {
                 NdArray b = parse_npy(bytes, "fuzz.npy");
                 size_t n = 1;
                 for (size_t d : b.shape) n *= d;
                 ASSERT_EQ(n, b.data.size());
                 joints_from_array(b, "fuzz.npy");
               });
  }
}

TEST(ParserFuzz, ExperimentYaml) { test::fuzz_experiment_yaml("experiment yaml (framework sections)", kMutations); }

// Aliases of aliases (the "billion laughs"): a small file naming a huge tree is refused or read
// in bounded time, not expanded until memory runs out.
TEST(ParserFuzz, NestedYamlAliasesStayBounded) {
  std::string y = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 9; ++i) {
    y += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) y += std::string(k ? ", " : "") + "*a" + std::to_string(i - 1);
    y += "]\n";
  }
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  try {
    Config c = Config::parse(y, "laughs.yaml");
    Config checked = c;
    validate_experiment(checked);
  } catch (const Error& e) {
    error = e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_NE(error.find("laughs.yaml"), std::string::npos) << error;
}

}  // namespace
}  // namespace effort
