// The consistency statistics on synthetic measurements whose answer is known.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/eval/consistency.h"
#include "tests/test_support.h"

namespace effort {
namespace {

/// 7 scales x 3 seeds; region 0 rises with the scale, region 1 falls, region 2 is noise.
std::vector<EvalSample> synthetic() {
  std::vector<EvalSample> out;
  const double noise[] = {0.3,  -0.2, 0.5,   -0.4, 0.1,  0.0,   -0.3, 0.2,   0.4,  -0.1, 0.6,
                          -0.5, 0.25, -0.35, 0.05, 0.45, -0.15, 0.35, -0.45, 0.15, -0.05};
  int k = 0;
  for (double scale : {0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3})
    for (int seed = 0; seed < 3; ++seed, ++k) {
      EvalSample s;
      s.scale = scale;
      s.seed = seed;
      s.effort.regions = {{"root", 0.01 * scale + 0.0001 * seed, 1.0 * scale},
                          {"head", 0.02 / scale, 2.0 / scale},
                          {"spine", 0.01 + 0.01 * noise[k], 1 + noise[k]}};
      s.laban = {scale * scale, scale * 3, 1.0 + noise[k]};
      out.push_back(s);
    }
  return out;
}

TEST(Consistency, ControlledPairsAndLabanShares) {
  PromptConsistency p = prompt_consistency({"a person walks", "lower_body"}, synthetic());
  ASSERT_EQ(p.regions, (std::vector<std::string>{"root", "head", "spine"}));
  EXPECT_DOUBLE_EQ(p.peak[0].rho, 1.0);
  EXPECT_TRUE(p.peak[0].exact);  // 7 seed-averaged points
  EXPECT_NEAR(p.peak[0].p, 2.0 / 5040, 1e-15);
  EXPECT_TRUE(controlled(p.peak[0]));
  EXPECT_DOUBLE_EQ(p.peak[1].rho, -1.0);
  EXPECT_FALSE(controlled(p.peak[1]));  // monotone, but the wrong way
  EXPECT_FALSE(p.peak_all[0].exact);    // 21 samples: the t approximation
  EXPECT_EQ(p.peak_all[0].n, 21);
  EXPECT_TRUE(controlled(p.weight));
  EXPECT_TRUE(controlled(p.time));
  Consistency c = summarise({p, p});
  EXPECT_NEAR(c.peak_pct, 100.0 / 3 + (controlled(p.peak[2]) ? 100.0 / 3 : 0), 1e-9);
  EXPECT_NEAR(c.weight_pct, 100, 1e-9);
  // The JSON has the fields the report reads.
  YAML::Node j = YAML::Load(dump_json(c.to_json()));
  EXPECT_NEAR(j["structural"]["peak_pct"].as<double>(), c.peak_pct, 1e-6);
  EXPECT_NEAR(j["laban"]["weight_pct"].as<double>(), 100, 1e-9);
  ASSERT_EQ(j["per_prompt"].size(), 2u);
  EXPECT_EQ(j["per_prompt"][0]["prompt"].as<std::string>(), "a person walks");
  EXPECT_EQ(j["per_prompt"][0]["samples"].size(), 21u);
  EXPECT_TRUE(j["per_prompt"][0]["regions"]["root"]["peak"]["controlled"].as<bool>());
}

TEST(Consistency, PromptFiles) {
  test::TempDir d;
  test::write_text(d / "p.yaml", "lower_body: [a person walks]\nupper_body: [a person waves, a person punches]\n");
  auto p = load_eval_prompts(d / "p.yaml");
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[2].text, "a person punches");
  EXPECT_EQ(p[2].category, "upper_body");
  test::write_text(d / "bad.yaml", "[1, 2");
  EXPECT_TRUE(test::error_of([&] { load_eval_prompts(d / "bad.yaml"); }).rfind(d / "bad.yaml", 0) == 0);
  test::write_text(d / "empty.yaml", "{}");
  EXPECT_EQ(test::error_of([&] { load_eval_prompts(d / "empty.yaml"); }), d / "empty.yaml" + ": lists no prompts");
  auto shipped = load_eval_prompts(std::string(EFFORT_SOURCE_DIR) + "/experiments/eval/prompts.yaml");
  EXPECT_EQ(shipped.size(), 12u);
  EXPECT_EQ(load_eval_prompts(std::string(EFFORT_SOURCE_DIR) + "/experiments/eval/dev_prompts.yaml").size(), 12u);
}

}  // namespace
}  // namespace effort
