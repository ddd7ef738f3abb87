#include <gtest/gtest.h>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/schema.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using test::TempDir;
using test::write_text;

TEST(Config, BaseIncludesMergeAndRecordSources) {
  TempDir d;
  write_text(d / "base.yaml", "name: base\nseed: 3\ndata:\n  type: humanml3d\n  root: /a\n  split: val\n");
  write_text(d / "exp.yaml", "base: base.yaml\nname: exp\ndata:\n  root: /b\n");
  Config c = Config::load(d / "exp.yaml");
  EXPECT_EQ(c.at("name").as<std::string>(), "exp");
  EXPECT_EQ(c.at("seed").as<int>(), 3);
  EXPECT_EQ(c.at("data.root").as<std::string>(), "/b");
  EXPECT_EQ(c.at("data.split").as<std::string>(), "val");
  EXPECT_FALSE(c.has("base"));
  EXPECT_EQ(c.source("data.root").str(), d / "exp.yaml" + ":4:9");
  EXPECT_EQ(c.source("data.split").str(), d / "base.yaml" + ":6:10");
}

TEST(Config, APluginOfAnotherTypeReplacesTheBasesSection) {
  TempDir d;
  write_text(d / "base.yaml", "text: {type: clip, weights: w.pt}\nvae: {type: skeleton_vae, channels: 16}\n");
  write_text(d / "exp.yaml", "base: base.yaml\ntext: {type: learned, dim: 64}\nvae: {type: skeleton_vae, latent: 8}\n");
  Config c = Config::load(d / "exp.yaml");
  EXPECT_EQ(c.at("text.type").as<std::string>(), "learned");
  EXPECT_FALSE(c.has("text.weights"));  // clip's field means nothing to the learned encoder
  EXPECT_EQ(c.at("text.dim").as<int>(), 64);
  // The same type merges field by field, as every other mapping.
  EXPECT_EQ(c.at("vae.channels").as<int>(), 16);
  EXPECT_EQ(c.at("vae.latent").as<int>(), 8);
  // On the command line too: `text.type=clip` drops the learned encoder's dim.
  c.apply_override("text.type=clip");
  EXPECT_EQ(c.at("text.type").as<std::string>(), "clip");
  EXPECT_FALSE(c.has("text.dim"));
  c.apply_override("vae.type=skeleton_vae");  // the same type keeps its fields
  EXPECT_EQ(c.at("vae.channels").as<int>(), 16);
}

TEST(Config, CommandLineOverridesWinAndParseYaml) {
  Config c = Config::parse("a:\n  b: 1\n");
  c.apply_override("a.b=2.5");
  c.apply_override("a.c=[1, 2]");
  c.apply_override("x.y.z=text");
  EXPECT_DOUBLE_EQ(c.at("a.b").as<double>(), 2.5);
  EXPECT_EQ(c.at("a.c").size(), 2u);
  EXPECT_EQ(c.at("x.y.z").as<std::string>(), "text");
  EXPECT_EQ(c.source("a.b").str(), "command line");
  EXPECT_THROW(c.apply_override("novalue"), Error);
  EXPECT_THROW(c.apply_override("a.b.c=1"), Error);  // a.b is a value, not a mapping
}

TEST(Config, DumpShowsEverySource) {
  Config c = Config::parse("name: x\nlist: [1, 2]\n", "f.yaml");
  c.apply_override("seed=7");
  std::string d = c.dump();
  EXPECT_NE(d.find("name: x  # f.yaml:1:7"), std::string::npos) << d;
  EXPECT_NE(d.find("list: [1, 2]  # f.yaml:2:7"), std::string::npos) << d;
  EXPECT_NE(d.find("seed: 7  # command line"), std::string::npos) << d;
}

TEST(Config, MalformedYamlNamesFileLineAndColumn) {
  TempDir d;
  write_text(d / "bad.yaml", "name: x\ndata: [1, 2\n");
  try {
    Config::load(d / "bad.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kConfig);
    EXPECT_NE(std::string(e.what()).find(d / "bad.yaml:"), std::string::npos) << e.what();
    EXPECT_EQ(e.exit_code(), 2);
  }
}

TEST(Config, CircularAndMissingBasesAreErrors) {
  TempDir d;
  write_text(d / "a.yaml", "base: b.yaml\n");
  write_text(d / "b.yaml", "base: a.yaml\n");
  write_text(d / "c.yaml", "base: nope.yaml\n");
  write_text(d / "list.yaml", "- 1\n- 2\n");
  EXPECT_THROW(Config::load(d / "a.yaml"), Error);
  EXPECT_THROW(Config::load(d / "c.yaml"), Error);
  EXPECT_THROW(Config::load(d / "list.yaml"), Error);
  EXPECT_THROW(Config::load(d / "missing.yaml"), Error);
}

TEST(Schema, ReportsEveryErrorAtOnceWithPathsAndHints) {
  Schema s;
  s.integer("layers", 5, 1, 64, "blocks")
      .number("lr", 5e-4, 0, 1, "learning rate")
      .string("mode", "a", "m", {"alpha", "beta"});
  Config c = Config::parse("layers: 100\nlr: fast\nmode: alpah\nlayres: 3\n", "e.yaml");
  std::vector<ConfigIssue> issues;
  validate(c, "", s, issues);
  std::string all;
  for (const auto& i : issues) all += i.str() + "\n";
  ASSERT_EQ(issues.size(), 4u) << all;
  EXPECT_NE(all.find("e.yaml:4:1: layres: unknown key 'layres', did you mean 'layers'?"), std::string::npos) << all;
  EXPECT_NE(all.find("e.yaml:1:9: layers: value 100 out of range: expected integer in [1, 64]"), std::string::npos)
      << all;
  EXPECT_NE(all.find("lr: expected number in [0, 1], got 'fast'"), std::string::npos) << all;
  EXPECT_NE(all.find("did you mean 'alpha'?"), std::string::npos) << all;
}

TEST(Schema, FillsDefaultsWithDefaultSource) {
  Schema s;
  s.integer("layers", 5, 1, 64, "blocks");
  Config c = Config::parse("{}");
  std::vector<ConfigIssue> issues;
  validate(c, "", s, issues);
  EXPECT_TRUE(issues.empty());
  EXPECT_EQ(c.at("layers").as<int>(), 5);
  EXPECT_EQ(c.source("layers").str(), "default");
}

TEST(Schema, ExperimentValidatesPluginSections) {
  Config c = Config::parse("data:\n  type: humanml3dd\n", "exp.yaml");
  std::string m = test::error_of([&] { validate_experiment(c); });
  EXPECT_NE(m.find("exp.yaml:2:9: data.type: unknown dataset plugin 'humanml3dd', did you mean 'humanml3d'?"),
            std::string::npos)
      << m;
  Config ok = Config::parse("data:\n  type: humanml3d\n  split: test\n");
  validate_experiment(ok);
  EXPECT_EQ(ok.at("data.min_frames").as<int>(), 40);
  Config bad = Config::parse("data:\n  type: humanml3d\n  split: tset\n  min_frames: 0\n");
  std::string mb = test::error_of([&] { validate_experiment(bad); });
  EXPECT_NE(mb.find("2 errors"), std::string::npos) << mb;
  EXPECT_NE(mb.find("data.split"), std::string::npos) << mb;
  EXPECT_NE(mb.find("data.min_frames"), std::string::npos) << mb;
}

}  // namespace
}  // namespace effort
