// Captions, splits, `effort data prepare` on the real sample clips, and the dataset plugin.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "framework/core/config.h"
#include "framework/core/error.h"
#include "framework/core/registry.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"
#include "framework/data/captions.h"
#include "framework/data/content_speed.h"
#include "framework/data/dataset.h"
#include "framework/data/prepare.h"
#include "framework/data/splits.h"
#include "framework/motion/effort_metrics.h"
#include "framework/motion/humanml3d.h"
#include "framework/motion/skeleton.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace effort {
namespace {

TEST(Captions, HumanML3DLineFormatWithTokens) {
  auto c = captions_for_labels("wave-left-hand", "active");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].line(),
            "a person waves their left hand energetically.#a/DET person/NOUN wave/VERB their/DET left/ADJ hand/NOUN "
            "energetically/ADV#0.0#0.0");
  EXPECT_EQ(c[1].text, "an energetic person waves their left hand.");
  auto n = captions_for_labels("walk", "normal");
  EXPECT_EQ(n[0].text, "a person walks forward.");
  Caption p = parse_caption_line(c[0].line(), "t.txt:1");
  EXPECT_EQ(p.text, c[0].text);
  EXPECT_EQ(p.tokens.size(), 7u);
  EXPECT_THROW(parse_caption_line("no separators", "t.txt:1"), Error);
  EXPECT_THROW(parse_caption_line("#a/DET#0#0", "t.txt:1"), Error);
}

TEST(Splits, StratifiedDeterministicAndEveryStratumInEverySplit) {
  std::map<std::string, std::string> strata;
  for (int i = 0; i < 40; ++i) strata["walk_" + std::to_string(i)] = "walk";
  for (int i = 0; i < 5; ++i) strata["bow_" + std::to_string(i)] = "bow";
  auto a = stratified_split(strata, {}, 7), b = stratified_split(strata, {}, 7), c = stratified_split(strata, {}, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::map<std::string, std::map<std::string, int>> count;
  for (const auto& [k, s] : a) count[strata[k]][s]++;
  EXPECT_EQ(count["walk"]["test"], 2);
  EXPECT_EQ(count["walk"]["val"], 6);
  EXPECT_EQ(count["walk"]["train"], 32);
  for (const char* s : {"train", "val", "test"}) EXPECT_GE(count["bow"][s], 1) << s;
}

TEST(Prepare, LabelsComeFromBandaiFileNames) {
  ClipLabels l = labels_from_name("dataset-2_wave-left-hand_active_001.bvh");
  EXPECT_EQ(l.dataset, "dataset-2");
  EXPECT_EQ(l.content, "wave-left-hand");
  EXPECT_EQ(l.style, "active");
  EXPECT_EQ(l.take, "001");
}

/// The rows of index.csv by id, as column -> text.
std::map<std::string, std::map<std::string, std::string>> index_rows(const std::string& dir) {
  std::ifstream in(dir + "/index.csv");
  std::string header, line;
  std::getline(in, header);
  auto cols = split(header, ',');
  std::map<std::string, std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    auto v = split(line, ',');
    for (size_t i = 0; i < cols.size() && i < v.size(); ++i) rows[v[0]][cols[i]] = v[i];
  }
  return rows;
}

class PreparedSamples : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    PrepareOptions o;
    o.source = test::samples();
    o.out = dir_->path();
    o.warp_copies = 2;
    // gtest reports a failure here as a skip of every test (ctest would count them passed):
    // each test fails on it in SetUp instead.
    try {
      summary_ = new PrepareSummary(prepare_dataset(o));
    } catch (const std::exception& e) {
      failure_ = e.what();
    }
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete dir_;
    summary_ = nullptr;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!summary_) FAIL() << "preparing the sample clips failed: " << failure_;
  }
  static inline std::string failure_;
  static double effort_of(const std::string& id, const std::string& column);
  static test::TempDir* dir_;
  static PrepareSummary* summary_;
};
test::TempDir* PreparedSamples::dir_ = nullptr;
PrepareSummary* PreparedSamples::summary_ = nullptr;

double PreparedSamples::effort_of(const std::string& id, const std::string& column) {
  auto rows = index_rows(dir_->path());
  auto it = rows.find(id);
  if (it == rows.end()) {
    ADD_FAILURE() << "no row " << id;
    return 0;
  }
  return std::stod(it->second.at(column));
}

TEST_F(PreparedSamples, WritesTheHumanML3DLayout) {
  const std::string& d = dir_->path();
  for (const char* f : {"Mean.npy", "Std.npy", "train.txt", "val.txt", "test.txt", "all.txt", "index.csv",
                        "baseline_effort.yaml", "README.md"})
    EXPECT_TRUE(fs::exists(d + "/" + f)) << f;
  EXPECT_TRUE(fs::exists(d + "/new_joint_vecs/dataset-2_walk_normal_001.npy"));
  EXPECT_TRUE(fs::exists(d + "/new_joints/F1_dataset-2_walk_normal_001.npy"));
  EXPECT_TRUE(fs::exists(d + "/texts/S2_dataset-2_walk_normal_001_w1.txt"));  // slowed x3: cut into windows
  EXPECT_EQ(summary_->clips_read, 12);
  // dash_normal_001 has 20 frames at 30 fps: 13 at 20 fps, too short.
  EXPECT_EQ(summary_->clips_used, 11);
  EXPECT_EQ(summary_->skipped.at("shorter than 40 frames at 20 fps"), 1);
  NdArray f = read_npy(d + "/new_joint_vecs/dataset-2_walk_normal_001.npy");
  EXPECT_EQ(f.shape[1], 263u);
  EXPECT_LE(f.shape[0], 196u);
  EXPECT_GE(f.shape[0], 40u);
  NdArray s = read_npy(d + "/Std.npy");
  for (double v : s.data) EXPECT_GT(v, 0);
}

TEST_F(PreparedSamples, EffortTableIsPlausible) {
  // Walking: legs and arms move more than the root at their peak.
  for (const char* id : {"dataset-2_walk_normal_001", "dataset-1_walk_tired_001", "dataset-2_walk_active_001"}) {
    double root = effort_of(id, "root_peak");
    for (const char* r : {"left_lower_peak", "right_lower_peak", "left_upper_peak", "right_upper_peak"})
      EXPECT_GT(effort_of(id, r), root) << id << " " << r;
    EXPECT_GT(effort_of(id, "left_lower_collective"), 0.98 * effort_of(id, "root_collective")) << id;
  }
  // One-hand waves: the waving arm far above the still one.
  EXPECT_GT(effort_of("dataset-2_wave-left-hand_active_001", "left_upper_peak"),
            3 * effort_of("dataset-2_wave-left-hand_active_001", "right_upper_peak"));
  EXPECT_GT(effort_of("dataset-2_wave-right-hand_exhausted_001", "right_upper_collective"),
            3 * effort_of("dataset-2_wave-right-hand_exhausted_001", "left_upper_collective"));
  // Faster copies have higher peaks.
  EXPECT_GT(effort_of("F2_dataset-2_walk_normal_001", "root_peak"),
            2 * effort_of("dataset-2_walk_normal_001", "root_peak"));
  EffortTable t = read_baseline_effort(dir_->path() + "/baseline_effort.yaml");
  EXPECT_EQ(t.regions.size(), 7u);
  EXPECT_NEAR(t.region("root").peak, summary_->baseline.region("root").peak, 1e-6);
}

TEST_F(PreparedSamples, HeldStillCopiesLowerTheHeldRegionsEffort) {
  std::ifstream in(dir_->path() + "/index.csv");
  std::string header, line;
  std::getline(in, header);
  auto cols = split(header, ',');
  size_t aug = std::find(cols.begin(), cols.end(), "augment") - cols.begin();
  ASSERT_LT(aug, cols.size());
  int copies = 0;
  std::map<std::string, int> held_count;
  while (std::getline(in, line)) {
    auto v = split(line, ',');
    if (!starts_with(v[0], "Z")) continue;
    ++copies;
    ASSERT_TRUE(starts_with(v.at(aug), "still:")) << line;
    std::string original = v[0].substr(3);
    for (const auto& region : split(v[aug].substr(6), '+')) {
      held_count[region]++;
      ASSERT_TRUE(region == "left_upper" || region == "right_upper") << line;
      // Copies whose held arm still moved as much (it rides a walking or bowing body) are dropped.
      EXPECT_LT(effort_of(v[0], region + "_collective"), 0.85 * effort_of(original, region + "_collective"))
          << v[0] << " " << region;
    }
  }
  EXPECT_EQ(copies, summary_->still_written);
  EXPECT_GE(copies, 5);
  EXPECT_EQ(held_count.size(), 2u);
  EXPECT_GE(summary_->skipped.at("held-still copy with more than 80% of the original's displacement"), 5);
  // Waving in place: holding both arms leaves a tenth of their displacement.
  for (const char* r : {"left_upper_collective", "right_upper_collective"})
    EXPECT_LT(effort_of("Z2_dataset-2_wave-both-hands_normal_001", r),
              0.15 * effort_of("dataset-2_wave-both-hands_normal_001", r))
        << r;
  EXPECT_TRUE(fs::exists(dir_->path() + "/texts/Z1_dataset-2_wave-both-hands_normal_001.txt"));
  // The dataset reader can leave the held-still copies out while keeping the speed variants.
  Config c = Config::parse("data: {type: humanml3d, root: '" + dir_->path() + "', split: all, still: false}\n");
  validate_experiment(c);
  auto ds = Registry<Dataset>::instance().create(ConfigNode(c, "data"));
  EXPECT_EQ(ds->size(),
            static_cast<size_t>(summary_->motions_written + summary_->augmented_written + summary_->warped_written));
}

TEST_F(PreparedSamples, RegionWarpedCopiesMoveTheirRegionsApart) {
  auto rows = index_rows(dir_->path());
  int copies = 0, one = 0, two = 0;
  std::set<std::string> warped_regions;
  for (const auto& [id, row] : rows) {
    if (!is_region_warp_id(id)) continue;
    ++copies;
    const std::string& aug = row.at("augment");
    ASSERT_TRUE(starts_with(aug, "warp:")) << id << " " << aug;
    auto parts = split(aug.substr(5), '+');
    int faster = 0, slower = 0;
    for (const auto& part : parts) {
      auto rp = split(part, '*');
      ASSERT_EQ(rp.size(), 2u) << aug;
      double pace = std::stod(rp[1]);
      warped_regions.insert(rp[0]);
      // Paces between x1.3 and x2, either way (printed to 2 decimals).
      EXPECT_TRUE((pace >= 1.295 && pace <= 2.005) || (pace >= 0.495 && pace <= 1 / 1.3 + 0.005)) << aug;
      (pace > 1 ? faster : slower)++;
    }
    if (starts_with(id, "W1_")) {
      ++one;
      EXPECT_EQ(parts.size(), 1u) << aug;
    } else {
      ++two;
      EXPECT_EQ(faster, 1) << aug;  // one region sped up and another slowed down
      EXPECT_EQ(slower, 1) << aug;
    }
    EXPECT_TRUE(fs::exists(dir_->path() + "/texts/" + id + ".txt")) << id;
    EXPECT_TRUE(fs::exists(dir_->path() + "/new_joint_vecs/" + id + ".npy")) << id;
  }
  EXPECT_EQ(copies, summary_->warped_written);
  EXPECT_GE(one, 3);
  EXPECT_GE(two, 3);
  EXPECT_GE(warped_regions.size(), 4u);
  // Walking with a leg or the pelvis on another pace slides the feet: such copies are dropped.
  EXPECT_GE(summary_->skipped.at("region-warped copy whose feet slide more than the original's"), 1);
  // The reader can leave them out, and nothing else.
  Config c = Config::parse("data: {type: humanml3d, root: '" + dir_->path() + "', split: all, warped: false}\n");
  validate_experiment(c);
  auto ds = Registry<Dataset>::instance().create(ConfigNode(c, "data"));
  EXPECT_EQ(ds->size(),
            static_cast<size_t>(summary_->motions_written + summary_->augmented_written + summary_->still_written));
}

TEST(ContentSpeed, ContentComesFromTheIdWithoutCopyPrefixOrWindow) {
  EXPECT_EQ(content_of_motion_id("dataset-2_walk_normal_001"), "walk");
  EXPECT_EQ(content_of_motion_id("F1_dataset-2_walk_normal_001_w2"), "walk");
  EXPECT_EQ(content_of_motion_id("Z2_dataset-2_wave-both-hands_normal_001"), "wave-both-hands");
  EXPECT_EQ(content_of_motion_id("W2_dataset-2_wave-both-hands_normal_001_w1"), "wave-both-hands");
  EXPECT_EQ(content_of_motion_id("012314"), "012314");  // real HumanML3D ids carry no label
}

TEST_F(PreparedSamples, AdverbSpeedIsRelativeToTheContentsMedian) {
  Config c = Config::parse("data: {type: humanml3d, root: '" + dir_->path() + "', split: all, augmented: false}\n");
  validate_experiment(c);
  auto ds = Registry<Dataset>::instance().create(ConfigNode(c, "data"));
  const Grouping& g = SkeletonDef::builtin().effort_regions();
  std::vector<double> typical(g.groups.size(), 0.05);
  auto rel = [&](const std::string& id) {
    EffortTable t = compute_effort(hml::recover_from_ric(read_npy(dir_->path() + "/new_joint_vecs/" + id + ".npy")), g);
    double r = 0;
    for (size_t k = 0; k < g.groups.size(); ++k) r += t.regions[k].peak / typical[k];
    return r / g.groups.size();
  };
  std::vector<std::pair<std::string, double>> measured;
  for (size_t i = 0; i < ds->size(); ++i) measured.push_back({ds->item(i).id, rel(ds->item(i).id)});
  ContentSpeed cs = ContentSpeed::measure(measured);
  // Four walks (normal, active, exhausted, tired) make a median; the single bow does not.
  ASSERT_EQ(cs.median.count("walk"), 1u);
  EXPECT_EQ(cs.median.count("bow"), 0u);
  // The median of an even count is the mean of the middle two, so two walks are above it, two below.
  int above = 0;
  for (const char* id : {"dataset-2_walk_normal_001", "dataset-2_walk_active_001", "dataset-2_walk_exhausted_001",
                         "dataset-1_walk_tired_001"})
    above += cs.speed(id, rel(id)) > 1.0;
  EXPECT_EQ(above, 2);
  EXPECT_GT(cs.speed("dataset-2_walk_active_001", rel("dataset-2_walk_active_001")),
            cs.speed("dataset-2_walk_exhausted_001", rel("dataset-2_walk_exhausted_001")));
  // A copy played three times as fast is fast for a walk; the bow is measured against everything.
  EXPECT_GT(cs.speed("F2_dataset-2_walk_normal_001", rel("F2_dataset-2_walk_normal_001")), 1.3);
  EXPECT_NEAR(cs.speed("dataset-1_bow_old_001", 2 * cs.overall), 2.0, 1e-12);
  // Round trip through the run file, and bad files are errors naming the file.
  ContentSpeed back = ContentSpeed::from_yaml(cs.to_yaml(), "content_speed.yaml");
  EXPECT_NEAR(back.overall, cs.overall, 1e-9);
  EXPECT_NEAR(back.median.at("walk"), cs.median.at("walk"), 1e-9);
  std::string m = test::error_of([] { ContentSpeed::from_yaml("overall: -1\n", "cs.yaml"); });
  EXPECT_NE(m.find("cs.yaml"), std::string::npos) << m;
  m = test::error_of([] { ContentSpeed::from_yaml("overall: [1\n", "cs.yaml"); });
  EXPECT_NE(m.find("malformed"), std::string::npos) << m;
}

TEST(Prepare, BadHeldStillOptionsNameTheOptionAndTheChoices) {
  test::TempDir d;
  PrepareOptions o;
  o.source = test::samples();
  o.out = d.path();
  o.still_regions = {"left_uper"};
  std::string m = test::error_of([&] { prepare_dataset(o); });
  EXPECT_NE(m.find("--still-regions: no region 'left_uper'"), std::string::npos) << m;
  EXPECT_NE(m.find("left_upper"), std::string::npos) << m;
  o.still_regions = {"head"};
  o.still_copies = 3;
  m = test::error_of([&] { prepare_dataset(o); });
  EXPECT_NE(m.find("--still-copies must be 0, 1 or 2, got 3"), std::string::npos) << m;
  o.still_copies = 2;
  o.warp_copies = -1;
  m = test::error_of([&] { prepare_dataset(o); });
  EXPECT_NE(m.find("--warp-copies must be 0, 1 or 2, got -1"), std::string::npos) << m;
  o.warp_copies = 1;
  o.warp_regions = {"left_arm"};
  m = test::error_of([&] { prepare_dataset(o); });
  EXPECT_NE(m.find("--warp-regions: no region 'left_arm'"), std::string::npos) << m;
}

TEST_F(PreparedSamples, DatasetPluginReadsIt) {
  Config c = Config::parse("data: {type: humanml3d, root: '" + dir_->path() + "', split: all, augmented: false}\n");
  validate_experiment(c);
  auto ds = Registry<Dataset>::instance().create(ConfigNode(c, "data"));
  EXPECT_EQ(ds->size(), static_cast<size_t>(summary_->motions_written));
  EXPECT_EQ(ds->item(0).captions.size(), 3u);
  EXPECT_EQ(ds->mean().shape[0], 263u);
  NdArray j = ds->joints(0);
  EXPECT_EQ(j.shape[0], static_cast<size_t>(ds->item(0).frames()));
}

TEST(HumanML3DDataset, ReadsTheRealReleaseLayout) {
  test::TempDir d;
  for (const char* sub : {"new_joint_vecs", "new_joints", "texts"}) fs::create_directories(d / sub);
  fs::copy_file(test::hml_sample() + "/new_joint_vecs/012314.npy", d / "new_joint_vecs/012314.npy");
  fs::copy_file(test::hml_sample() + "/new_joints/012314.npy", d / "new_joints/012314.npy");
  fs::copy_file(test::hml_sample() + "/Mean.npy", d / "Mean.npy");
  fs::copy_file(test::hml_sample() + "/Std.npy", d / "Std.npy");
  test::write_text(d / "texts/012314.txt",
                   "a man walks in a circle.#a/DET man/NOUN walk/VERB in/ADP a/DET circle/NOUN#0.0#0.0\n"
                   "someone walks around.#someone/PRON walk/VERB around/ADV#nan#nan\n");
  test::write_text(d / "test.txt", "012314\nmissing_id\n");
  Config c = Config::parse("data: {type: humanml3d, root: '" + d.path() + "', split: test}\n");
  validate_experiment(c);
  auto ds = Registry<Dataset>::instance().create(ConfigNode(c, "data"));
  ASSERT_EQ(ds->size(), 1u);
  EXPECT_EQ(ds->item(0).frames(), 170);
  EXPECT_EQ(ds->item(0).captions[1].text, "someone walks around.");
}

TEST(HumanML3DDataset, MissingOrBrokenLayoutsAreClearErrors) {
  test::TempDir d;
  Config c = Config::parse("data: {type: humanml3d, root: '" + d.path() + "/nope'}\n");
  validate_experiment(c);
  EXPECT_THROW(Registry<Dataset>::instance().create(ConfigNode(c, "data")), Error);
  // Empty folder: no Mean.npy.
  Config e = Config::parse("data: {type: humanml3d, root: '" + d.path() + "'}\n");
  validate_experiment(e);
  EXPECT_THROW(Registry<Dataset>::instance().create(ConfigNode(e, "data")), Error);
  // Empty split list.
  fs::copy_file(test::hml_sample() + "/Mean.npy", d / "Mean.npy");
  fs::copy_file(test::hml_sample() + "/Std.npy", d / "Std.npy");
  test::write_text(d / "train.txt", "");
  EXPECT_THROW(Registry<Dataset>::instance().create(ConfigNode(e, "data")), Error);
}

TEST(Prepare, EmptyOrMissingSourcesAreClearErrors) {
  test::TempDir d, out;
  PrepareOptions o;
  o.source = d.path();
  o.out = out.path();
  EXPECT_THROW(prepare_dataset(o), Error);
  o.source = d / "nope";
  EXPECT_THROW(prepare_dataset(o), Error);
  // A folder whose only clip is malformed: skipped with its reason, then "no usable clips".
  test::write_text(d / "dataset-1_walk_normal_001.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0");
  o.source = d.path();
  try {
    prepare_dataset(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no usable clips"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace effort
