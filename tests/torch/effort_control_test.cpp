// Effort control on a model trained inside the test: the sample clips at several speeds (data
// prepare's augmentation) teach a tiny EMA model that effort input, and the CLI's requests must
// then move the measured effort the way they ask.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <sstream>

#include "tests/test_support.h"

namespace effort {
namespace {

using test::run_cli;

/// Mean over seeds 1..3 of the measured peak per region of one `effort sample` request.
std::map<std::string, double> mean_peaks(const std::string& run, const std::string& request, const std::string& out) {
  std::map<std::string, double> sum;
  for (int seed = 1; seed <= 3; ++seed) {
    std::string text;
    EXPECT_EQ(run_cli("sample --run " + run + " --prompt 'a person walks forward' --frames 64 --seed " +
                          std::to_string(seed) + " " + request + " --out " + out + " --json",
                      &text),
              0)
        << text;
    // The measured table is the JSON line after the aligned table.
    std::istringstream in(text);
    std::string line, json;
    while (std::getline(in, line))
      if (!line.empty() && line[0] == '{') json = line;
    YAML::Node j = YAML::Load(json);
    for (auto it = j["groups"].begin(); it != j["groups"].end(); ++it)
      sum[it->first.as<std::string>()] += it->second["peak"].as<double>() / 3;
  }
  return sum;
}

TEST(EffortControl, ATrainedModelFollowsTheRequestedEffort) {
  test::TempDir d;
  const std::string& data = test::prepared_sample_data();
  test::write_text(
      d / "tiny.yaml",
      "base: " + std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml\nname: control\ndata: {root: " + data +
          "}\nvae: {channels: 16, latent: 16}\ntext: {dim: 16, layers: 1}\n"
          "denoiser: {dim: 32, layers: 2, heads: 4, dropout: 0.0}\n"
          "train:\n  crop_frames: 48\n"
          "  vae: {steps: 100, batch_size: 8, warmup: 10, checkpoint_every: 100, val_every: 100, log_every: 50}\n"
          "  denoiser: {steps: 500, batch_size: 16, warmup: 10, checkpoint_every: 500, val_every: 500, log_every: 50, "
          "lr: 3.0e-3}\n"
          "sampling: {steps: 10}\n");
  std::string out;
  ASSERT_EQ(run_cli("train " + (d / "tiny.yaml") + " --run-dir " + (d / "run"), &out), 0) << out;
  const std::string run = d / "run", npy = d / "m.npy";
  auto slow = mean_peaks(run, "--scale 0.7", npy), fast = mean_peaks(run, "--scale 1.3", npy);
  ASSERT_EQ(slow.size(), 7u);
  for (const auto& [region, peak] : slow)
    EXPECT_GT(fast[region], peak) << region << ": --scale 1.3 must move it more than 0.7";
  // One region asked for more: that region's measured peak rises.
  auto less = mean_peaks(run, "--region left_lower=0.7", npy), more = mean_peaks(run, "--region left_lower=1.3", npy);
  EXPECT_GT(more["left_lower"], less["left_lower"]);
  // One region held still: that region's measured peak falls below the typical request's.
  auto typical = mean_peaks(run, "--scale 1", npy), held = mean_peaks(run, "--region left_upper=0", npy);
  EXPECT_LT(held["left_upper"], typical["left_upper"]);
}

}  // namespace
}  // namespace effort
