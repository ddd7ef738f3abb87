// The effort binary end to end: every bad input gives a clear message and a non-zero exit.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <sstream>

#include "framework/core/file_io.h"
#include "framework/motion/npy.h"
#include "tests/json_schema.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using test::run_cli;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(Cli, TheConfigurationReferenceIsWhatTheBinaryPrints) {
  // docs/reference/configuration.md is generated from the schemas: a changed field, default or
  // range must be regenerated into it, never edited by hand.
  std::string out;
  ASSERT_EQ(test::run_command(std::string(EFFORT_BINARY) + " plugins --schema --markdown 2>/dev/null", &out), 0) << out;
  const std::string checked_in = read_file(std::string(EFFORT_SOURCE_DIR) + "/docs/reference/configuration.md");
  EXPECT_TRUE(out == checked_in)
      << "docs/reference/configuration.md differs from the binary's reference; regenerate it with\n"
         "  build/effort plugins --schema --markdown > docs/reference/configuration.md";
  EXPECT_TRUE(contains(out, "| `denoiser.dropout` | number | `0.1` | [0, 0.9] |")) << out.substr(0, 2000);
  EXPECT_TRUE(contains(out, "### `ema`")) << out.substr(0, 2000);
  EXPECT_EQ(run_cli("plugins --markdown", &out), 1);
  EXPECT_TRUE(contains(out, "--markdown prints the whole configuration reference")) << out;
}

TEST(Cli, PluginsListsEveryKindWithDocs) {
  std::string out;
  ASSERT_EQ(run_cli("plugins", &out), 0) << out;
  EXPECT_TRUE(contains(out, "dataset:")) << out;
  EXPECT_TRUE(contains(out, "humanml3d")) << out;
  EXPECT_TRUE(contains(out, "bandai")) << out;
  ASSERT_EQ(run_cli("plugins bvh_preset", &out), 0);
  EXPECT_FALSE(contains(out, "humanml3d"));
  EXPECT_EQ(run_cli("plugins datset", &out), 1);
  EXPECT_TRUE(contains(out, "did you mean 'dataset'?")) << out;
}

TEST(Cli, ConfigPrintsResolvedYamlWithSources) {
  std::string out;
  std::string exp = std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml";
  ASSERT_EQ(run_cli(exp + " data.split=val", nullptr), 2);  // not a command
  ASSERT_EQ(run_cli("config " + exp + " data.split=val", &out), 0) << out;
  EXPECT_TRUE(contains(out, "split: val  # command line")) << out;
  EXPECT_TRUE(contains(out, "experiments/data.yaml:4:9")) << out;
  EXPECT_TRUE(contains(out, "limit: 0  # default")) << out;
}

TEST(Cli, ConfigErrorsExitTwoAndListEveryProblem) {
  test::TempDir d;
  test::write_text(d / "bad.yaml", "name: x\ndata:\n  type: humanml3d\n  split: trian\n  min_frames: -3\nseeed: 4\n");
  std::string out;
  EXPECT_EQ(run_cli("config " + (d / "bad.yaml"), &out), 2);
  EXPECT_TRUE(contains(out, "3 errors")) << out;
  EXPECT_TRUE(contains(
      out, "bad.yaml:4:10: data.split: 'trian' is not one of: train, val, test, comp, all, did you mean 'train'?"))
      << out;
  EXPECT_TRUE(contains(out, "bad.yaml:6:1: seeed: unknown key 'seeed', did you mean 'seed'?")) << out;
  EXPECT_TRUE(contains(out, "data.min_frames: value -3 out of range")) << out;
  test::write_text(d / "broken.yaml", "name: [x\n");
  EXPECT_EQ(run_cli("config " + (d / "broken.yaml"), &out), 2);
  EXPECT_TRUE(contains(out, "malformed YAML")) << out;
  EXPECT_EQ(run_cli("config " + (d / "missing.yaml"), &out), 1);
  EXPECT_EQ(run_cli("config " + (d / "bad.yaml") + " noequals", &out), 2);
}

// A shipped experiment file that does not validate would fail only when someone trains it.
TEST(Cli, EveryShippedExperimentFileValidates) {
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(EFFORT_SOURCE_DIR) + "/experiments")) {
    if (e.path().extension() != ".yaml") continue;
    ++files;
    std::string out;
    EXPECT_EQ(run_cli("config " + e.path().string(), &out), 0) << e.path() << "\n" << out;
    if (contains(out, "sweep:")) {
      EXPECT_EQ(run_cli("sweep " + e.path().string() + " --dry-run", &out), 0) << e.path() << "\n" << out;
    }
  }
  EXPECT_GE(files, 7);
}

// paper.yaml is the paper as written: the frozen CLIP tower and the paper's sampler. Without CLIP's
// weights it stops before the VAE trains, saying what is missing.
TEST(Cli, PaperYamlIsThePaperAndNeedsClipWeightsUpFront) {
  std::string out;
  const std::string exp = std::string(EFFORT_SOURCE_DIR) + "/experiments/paper.yaml";
  ASSERT_EQ(run_cli("config " + exp + " --no-sources", &out), 0) << out;
  EXPECT_TRUE(contains(out, "type: clip")) << out;
  EXPECT_TRUE(contains(out, "effort_term: 0\n")) << out;
  EXPECT_TRUE(contains(out, "still: false")) << out;
  ASSERT_EQ(
      run_cli("config " + std::string(EFFORT_SOURCE_DIR) + "/experiments/ours_paper_size.yaml --no-sources", &out), 0)
      << out;
  EXPECT_TRUE(contains(out, "type: learned")) << out;
  EXPECT_FALSE(contains(out, "weights:")) << out;
  EXPECT_TRUE(contains(out, "effort_term: 1\n")) << out;
  test::TempDir d;
  EXPECT_EQ(run_cli("train " + exp + " data.root=" + test::prepared_sample_data() +
                        " text.weights=" + (d / "clip_text.pt") + " --run-dir " + (d / "run"),
                    &out),
            1);
  EXPECT_TRUE(contains(out, "clip_text.pt") && contains(out, "cannot open CLIP weights")) << out;
  EXPECT_FALSE(std::filesystem::exists(d / "run/vae")) << "the VAE trained before the text encoder was checked";
}

TEST(Cli, SweepDryRunPrintsValidatedRuns) {
  std::string out;
  ASSERT_EQ(run_cli("sweep " + std::string(EFFORT_SOURCE_DIR) + "/experiments/ablations.yaml --dry-run", &out), 0)
      << out;
  EXPECT_TRUE(contains(out, "6 runs (all validated)")) << out;
  EXPECT_TRUE(contains(out, "ema_peak_only")) << out;
  EXPECT_TRUE(contains(out, "conditioning.metrics=[peak]")) << out;
  EXPECT_TRUE(contains(out, "no_augmentation")) << out;
  EXPECT_TRUE(contains(out, "data.augmented=false")) << out;
  // A point that names an unknown plugin is refused before anything runs.
  EXPECT_EQ(run_cli("sweep " + std::string(EFFORT_SOURCE_DIR) +
                        "/experiments/ablations.yaml 'sweep.runs.0.set={conditioning.type: emma}' --dry-run",
                    &out),
            2);
  EXPECT_TRUE(contains(out, "did you mean 'ema'?")) << out;
}

TEST(Cli, MotionCommandsRoundTripARealClip) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli("motion fk " + test::samples() + "/dataset-2_wave-left-hand_active_001.bvh --preset bandai --out " +
                        (d / "j30.npy"),
                    &out),
            0)
      << out;
  NdArray j30 = read_npy(d / "j30.npy");
  EXPECT_EQ(j30.shape, (std::vector<size_t>{181, 22, 3}));
  ASSERT_EQ(run_cli("effort " + (d / "j30.npy") + " --fps 30 --json", &out), 0) << out;
  EXPECT_TRUE(contains(out, "{\"fps\":20,\"frames\":121,\"groups\":{\"root\":{\"peak\":")) << out;
  ASSERT_EQ(run_cli("motion features " + (d / "j30.npy") + " --out " + (d / "f.npy"), &out), 0) << out;
  ASSERT_EQ(run_cli("motion joints " + (d / "f.npy") + " --out " + (d / "j.npy"), &out), 0) << out;
  EXPECT_EQ(read_npy(d / "j.npy").shape, (std::vector<size_t>{180, 22, 3}));
  ASSERT_EQ(run_cli("effort " + (d / "j.npy") + " --grouping salad_effective", &out), 0) << out;
  EXPECT_TRUE(contains(out, "left_upper")) << out;
}

TEST(Cli, EveryCommandPrintsItsUsageOnHelp) {
  std::string list;
  ASSERT_EQ(run_cli("--help", &list), 0) << list;
  std::vector<std::string> names;
  std::istringstream in(list);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("  ", 0) != 0) continue;
    auto end = line.find("  ", 2);
    names.push_back(line.substr(2, end - 2));
  }
  ASSERT_GE(names.size(), 15u) << list;
  // Every command on --help; -h on a few (each start of the binary costs about a second here).
  for (const auto& n : names) {
    for (const char* flag : {"--help", "-h"}) {
      if (std::string(flag) == "-h" && n != "train" && n != "data prepare" && n != "serve") continue;
      std::string out;
      EXPECT_EQ(run_cli(n + " " + flag, &out), 0) << n << " " << flag << "\n" << out;
      EXPECT_EQ(out.rfind("usage: effort " + n, 0), 0u) << n << " " << flag << "\n" << out;
    }
  }
  std::string out;
  EXPECT_EQ(run_cli("help data prepare", &out), 0);
  EXPECT_EQ(run_cli("help data", &out), 0);
  EXPECT_TRUE(out.find("usage: effort data prepare") != std::string::npos) << out;
  EXPECT_EQ(run_cli("help smaple", &out), 2);
  EXPECT_TRUE(out.find("unknown command 'smaple', did you mean 'sample'?") != std::string::npos) << out;
}

TEST(Cli, BadInputsFailWithClearMessages) {
  test::TempDir d;
  std::string out;
  std::string bvh = read_file(test::samples() + "/dataset-2_walk_normal_001.bvh");
  test::write_text(d / "cut.bvh", bvh.substr(0, bvh.size() / 2));
  EXPECT_EQ(run_cli("motion fk " + (d / "cut.bvh") + " --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "cut.bvh:") && contains(out, "truncated motion data")) << out;
  EXPECT_FALSE(std::filesystem::exists(d / "x.npy"));
  EXPECT_EQ(
      run_cli("motion fk " + test::samples() + "/dataset-2_walk_normal_001.bvh --preset cmu --out " + (d / "x.npy"),
              &out),
      1);
  EXPECT_TRUE(contains(out, "which the file does not have")) << out;
  EXPECT_EQ(
      run_cli("motion fk " + test::samples() + "/dataset-2_walk_normal_001.bvh --preset nope --out " + (d / "x.npy"),
              &out),
      1);
  EXPECT_TRUE(contains(out, "unknown BVH preset 'nope'")) << out;
  test::write_text(d / "text.npy", "not numpy");
  EXPECT_EQ(run_cli("effort " + (d / "text.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "not a .npy file")) << out;
  NdArray wrong;
  wrong.shape = {10, 21, 3};
  wrong.data.assign(630, 0);
  write_npy(d / "wrong.npy", wrong);
  EXPECT_EQ(run_cli("effort " + (d / "wrong.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "expected 22 joints")) << out;
  NdArray nan;
  nan.shape = {10, 22, 3};
  nan.data.assign(660, 0);
  nan.data[5] = std::numeric_limits<double>::quiet_NaN();
  write_npy(d / "nan.npy", nan);
  EXPECT_EQ(run_cli("motion features " + (d / "nan.npy") + " --out " + (d / "f.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "NaN")) << out;
  EXPECT_EQ(run_cli("motion joints " + (d / "wrong.npy") + " --out " + (d / "f.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "expected HumanML3D features of shape (frames, 263)")) << out;
  EXPECT_EQ(run_cli("effort " + (d / "missing.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "does not exist")) << out;
  EXPECT_EQ(run_cli("effort " + (d / "wrong.npy") + " --grouping nope", &out), 1);
  EXPECT_EQ(run_cli("effort --jsn x", &out), 1);
  EXPECT_TRUE(contains(out, "unknown option --jsn, did you mean 'json'?")) << out;
  EXPECT_EQ(run_cli("frobnicate", &out), 2);
  EXPECT_EQ(run_cli("data prepare --source " + (d / "empty") + " --out " + (d / "o"), &out), 1);
  EXPECT_TRUE(contains(out, "does not exist")) << out;
  EXPECT_EQ(run_cli("data prepare --source " + test::samples() + " --out " + (d / "w") + " --warp-copies 3", &out), 1);
  EXPECT_TRUE(contains(out, "--warp-copies")) << out;
  EXPECT_EQ(
      run_cli("eval selectivity-reference --source " + test::samples() + " --contents walk,moonwalk --out " + (d / "r"),
              &out),
      1);
  EXPECT_TRUE(contains(out, "no clip with content 'moonwalk'")) << out;
  EXPECT_EQ(
      run_cli("eval selectivity-reference --source " + test::samples() + " --contents dash --out " + (d / "r"), &out),
      1);
  EXPECT_TRUE(contains(out, "every chosen clip is shorter than 40 frames at the largest pace")) << out;
}

TEST(Cli, SelectivityReferenceOnRealClips) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli("eval selectivity-reference --source " + test::samples() +
                        " --contents wave-both-hands,walk --per-content 1 --frames 60 --out " + (d / "r"),
                    &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "(14 clip x region targets)")) << out;
  EXPECT_TRUE(contains(out, "leakage into regions not riding on the target: peak ")) << out;
  EXPECT_TRUE(contains(out, "change of the other regions, mean |gain - 1|: peak ")) << out;
  EXPECT_TRUE(std::filesystem::exists((d / "r") + "/selectivity-reference.json"));
  EXPECT_EQ(test::file_schema_violation((d / "r") + "/selectivity-reference.json", "selectivity"), "");
}

TEST(Cli, DataPrepareAndInfoOnRealClips) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli("data prepare --source " + test::samples() + " --out " + (d / "bn") + " --no-augment", &out), 0)
      << out;
  EXPECT_TRUE(
      contains(out, "clips read 12, used 11; motions written 12 (+0 augmented, +0 held still, +0 region-warped)"))
      << out;
  EXPECT_TRUE(contains(out, "1 x shorter than 40 frames at 20 fps")) << out;
  EXPECT_TRUE(contains(out, "left_upper")) << out;
  ASSERT_EQ(run_cli("data info --root " + (d / "bn") + " --split all", &out), 0) << out;
  EXPECT_TRUE(contains(out, "12 motions")) << out;
}

}  // namespace
}  // namespace effort
