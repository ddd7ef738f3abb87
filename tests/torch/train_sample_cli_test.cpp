// effort train and effort sample end to end on the real sample clips, with a tiny model.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "framework/motion/npy.h"
#include "tests/json_schema.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using test::run_cli;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(TrainSampleCli, TrainsBothStagesResumesAndSamplesWithEffortControl) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli("data prepare --source " + test::samples() + " --out " + (d / "data"), &out), 0) << out;
  std::string exp = std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml";
  std::string tiny =
      " data.root=" + (d / "data") +
      " denoiser.dim=32 text.dim=16 train.vae.steps=6 train.denoiser.steps=6 train.vae.checkpoint_every=3"
      " train.denoiser.checkpoint_every=3 train.vae.batch_size=4 train.denoiser.batch_size=4 train.crop_frames=48";
  ASSERT_EQ(run_cli("train " + exp + tiny + " --run-dir " + (d / "run"), &out), 0) << out;
  for (const char* f : {"config.yaml", "Mean.npy", "Std.npy", "vocab.txt", "latent.yaml", "effort_normalisation.yaml",
                        "content_speed.yaml", "baseline_effort.yaml", "skeleton.yaml", "vae/best/model.pt",
                        "vae/ckpt-00000006/optimizer.pt", "denoiser/best/model.pt", "denoiser/metrics.jsonl"})
    EXPECT_TRUE(std::filesystem::exists(d / "run/" + f)) << f;
  EXPECT_TRUE(contains(read_file(d / "run/config.yaml"), "text_dim: 16  # derived from the text encoder"));
  // Resuming a finished run trains nothing more.
  ASSERT_EQ(run_cli("train " + exp + tiny + " train.denoiser.steps=8 --stage denoiser --run-dir " + (d / "run"), &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "resumed from")) << out;
  EXPECT_TRUE(std::filesystem::exists(d / "run/denoiser/ckpt-00000008"));

  std::string sample =
      "sample --run " + (d / "run") + " --prompt \"a person waves both hands\" --frames 30 --steps 4 --seed 3";
  ASSERT_EQ(run_cli(sample + " --scale 1.2 --region left_upper=peak:0.05,collective:1.5 --region right_upper=0 --out " +
                        (d / "m.npy") + " --features " + (d / "f.npy") + " --bvh " + (d / "m.bvh") + " --gif " +
                        (d / "m.gif") + " --json",
                    &out),
            0)
      << out;
  EXPECT_EQ(read_npy(d / "m.npy").shape, (std::vector<size_t>{32, 22, 3}));  // rounded up to a multiple of 4
  EXPECT_EQ(read_npy(d / "f.npy").shape, (std::vector<size_t>{32, 263}));
  EXPECT_TRUE(std::filesystem::exists(d / "m.bvh"));
  EXPECT_TRUE(std::filesystem::exists(d / "m.gif"));
  EXPECT_TRUE(contains(out, "left_upper      absolute      0.05000")) << out;  // requested peak, as given
  EXPECT_TRUE(contains(out, "right_upper        still      0.00000")) << out;  // stilled region
  EXPECT_TRUE(contains(out, "{\"fps\":20,\"frames\":32")) << out;
  // The same seed gives the same motion.
  ASSERT_EQ(run_cli(sample + " --scale 1.2 --region left_upper=peak:0.05,collective:1.5 --region right_upper=0 --out " +
                        (d / "m2.npy"),
                    &out),
            0);
  EXPECT_EQ(read_npy(d / "m.npy").data, read_npy(d / "m2.npy").data);

  // Effort guidance pushes away from the typical request, so it changes this one and leaves a
  // typical one (scale 1, no region) as it was.
  ASSERT_EQ(run_cli(sample +
                        " --scale 1.2 --region left_upper=peak:0.05,collective:1.5 --region right_upper=0 "
                        "--effort-guidance 2 --out " +
                        (d / "m3.npy"),
                    &out),
            0)
      << out;
  EXPECT_NE(read_npy(d / "m.npy").data, read_npy(d / "m3.npy").data);
  ASSERT_EQ(run_cli(sample + " --out " + (d / "t0.npy"), &out), 0) << out;
  ASSERT_EQ(run_cli(sample + " --effort-guidance 2 --out " + (d / "t2.npy"), &out), 0) << out;
  const auto t0 = read_npy(d / "t0.npy").data, t2 = read_npy(d / "t2.npy").data;
  ASSERT_EQ(t0.size(), t2.size());
  for (size_t i = 0; i < t0.size(); ++i) ASSERT_NEAR(t0[i], t2[i], 1e-4) << i;

  // The effort term steers what the request names (the left arm's peak, both metrics of the
  // right leg) toward it: the motion ends nearer what was asked than without it (the same seed
  // and noise).
  auto request_error = [&](const std::string& flags) {
    std::string text;
    EXPECT_EQ(
        run_cli(sample + " --region left_upper=peak:0.05 --region right_lower=1.3 " + flags + " --out " + (d / "e.npy"),
                &text),
        0)
        << text;
    std::istringstream in(text);
    std::string name, peak_as, coll_as;
    double peak_req, peak_got, coll_req, coll_got, sum = 0;
    int n = 0;
    for (std::string line; std::getline(in, line);) {
      std::istringstream row(line);
      if (!(row >> name >> peak_as >> peak_req >> peak_got >> coll_as >> coll_req >> coll_got)) continue;
      if (name == "left_upper" || name == "right_lower") {
        sum += std::pow(std::log(peak_got / peak_req), 2);
        ++n;
      }
      if (name == "right_lower") {
        sum += std::pow(std::log(coll_got / coll_req), 2);
        ++n;
      }
    }
    EXPECT_EQ(n, 3) << text;
    return sum / std::max(1, n);
  };
  const double free_error = request_error(""), steered_error = request_error("--effort-term 0.5");
  EXPECT_LT(steered_error, 0.5 * free_error) << free_error << " -> " << steered_error;
  // The regions a request does not name are held at what the same request without its named
  // targets gives (same seed): asking the left arm for 1.5x leaves the other regions' peaks
  // near that motion's (the reference pass runs first, in the same call).
  // The table says how each metric was asked for, and a held metric's requested value is the
  // reference motion's (not the typical effort): "requested vs measured" reads true.
  std::map<std::string, std::pair<std::string, double>> asked;  // region -> (peak as, peak req)
  auto peaks = [&](const std::string& flags) {
    std::string text;
    EXPECT_EQ(run_cli(sample + " " + flags + " --out " + (d / "h.npy"), &text), 0) << text;
    std::map<std::string, double> got;
    std::istringstream in(text);
    std::string name, peak_as, coll_as;
    double peak_req, peak_got, coll_req, coll_got;
    asked.clear();
    for (std::string line; std::getline(in, line);) {
      std::istringstream row(line);
      if (row >> name >> peak_as >> peak_req >> peak_got >> coll_as >> coll_req >> coll_got)
        got[name] = peak_got, asked[name] = {peak_as, peak_req};
    }
    EXPECT_EQ(got.size(), 7u) << text;
    return got;
  };
  const auto plain = peaks("");
  for (const auto& [region, a] : asked) EXPECT_EQ(a.first, "overall") << region;
  const auto held = peaks("--region left_upper=1.5 --effort-term 1");
  EXPECT_EQ(asked.at("left_upper").first, "scale");
  for (const auto& [region, a] : asked) {
    if (region == "left_upper") continue;
    EXPECT_EQ(a.first, "held") << region;
    // Held at the reference: the same request without the left arm's target, which is the
    // plain request here (same seed, no overall scale).
    EXPECT_NEAR(a.second, plain.at(region), 1e-4 + 1e-3 * plain.at(region)) << region;
  }
  double moved = 0;
  for (const auto& [region, p] : plain)
    if (region != "left_upper") moved = std::max(moved, std::abs(std::log(held.at(region) / p)));
  // Measured 0.21 at 4 DDIM steps on this tiny model (the first-order steps leave some of it).
  EXPECT_LT(moved, 0.3) << "the largest change of a held region's peak (log ratio)";
  // A request that names no region is not steered: the same motion as without the term.
  ASSERT_EQ(run_cli(sample + " --scale 1.2 --effort-term 1 --out " + (d / "s1.npy"), &out), 0) << out;
  ASSERT_EQ(run_cli(sample + " --scale 1.2 --out " + (d / "s0.npy"), &out), 0) << out;
  EXPECT_EQ(read_npy(d / "s1.npy").data, read_npy(d / "s0.npy").data);
  EXPECT_EQ(run_cli(sample + " --effort-term 2 --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "effort_term: 2 is outside the allowed range [0, 1]")) << out;

  // The consistency protocol on this run, reduced: 2 prompts, 1 seed, 2 DDIM steps.
  test::write_text(d / "prompts.yaml",
                   "upper_body: [a person waves both hands]\nlower_body: [a person walks forward]\n");
  ASSERT_EQ(run_cli("eval consistency --run " + (d / "run") + " --out " + (d / "eval") + " --prompts " +
                        (d / "prompts.yaml") + " --seeds 1 --steps 2 --frames 24",
                    &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "structural monotonicity")) << out;
  {
    EXPECT_EQ(test::file_schema_violation(d / "eval/consistency.json", "consistency"), "");
    std::string json = read_file(d / "eval/consistency.json");
    for (const char* key :
         {"\"structural\"", "\"peak_pct\"", "\"collective_pct_all\"", "\"laban\"", "\"flow_pct\"", "\"per_prompt\""})
      EXPECT_TRUE(contains(json, key)) << key;
    EXPECT_TRUE(contains(json, "\"prompt\":\"a person walks forward\"")) << json.substr(0, 300);
  }
  // Effort MAE, reduced, with the effort term: real clips' feet slide, so their skating is positive.
  ASSERT_EQ(run_cli("eval effort-mae --run " + (d / "run") + " --out " + (d / "eval") +
                        " --split all --limit 2 --steps 2 --effort-term 0.5",
                    &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "skate m/fr.")) << out;
  EXPECT_TRUE(contains(out, "  the clips ")) << out;
  {
    EXPECT_EQ(test::file_schema_violation(d / "eval/effort-mae.json", "effort-mae"), "");
    YAML::Node j = YAML::Load(read_file(d / "eval/effort-mae.json"));
    EXPECT_EQ(j["clips"].as<int>(), 2);
    EXPECT_GT(j["foot_skate"]["clips"].as<double>(), 0.0);
    EXPECT_GT(j["foot_skate"]["requested"].as<double>(), 0.0);
  }
  EXPECT_EQ(run_cli("eval effort-mae --run " + (d / "run") + " --out " + (d / "eval") + " --effort-term -0.5", &out),
            1);
  EXPECT_TRUE(contains(out, "effort_term: -0.5 is outside the allowed range [0, 1]")) << out;
  EXPECT_EQ(
      run_cli("eval consistency --run " + (d / "run") + " --out " + (d / "eval") + " --prompts " + (d / "nope.yaml"),
              &out),
      1);
  EXPECT_EQ(run_cli("eval consistency --run " + (d / "run") + " --out " + (d / "eval") + " --prompts " +
                        (d / "prompts.yaml") + " --seeds 0",
                    &out),
            1);
  EXPECT_TRUE(contains(out, "--seeds: 0 is outside the allowed range [1, 100]")) << out;

  // A target no training motion came near is refused, naming the region, value and range; the
  // user may ask anyway. The run records its training range.
  EXPECT_TRUE(std::filesystem::exists(d / "run/effort_range.yaml"));
  EXPECT_EQ(run_cli(sample + " --region right_lower=peak:5 --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "regions[right_lower].peak: 5 m/frame") && contains(out, "--allow-extrapolation")) << out;
  EXPECT_EQ(run_cli(sample + " --region right_lower=peak:5 --allow-extrapolation --out " + (d / "x.npy"), &out), 0)
      << out;
  // Bad requests fail clearly.
  EXPECT_EQ(run_cli(sample + " --effort-guidance -1 --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "effort_guidance: -1 is outside the allowed range [0, 20]")) << out;
  // Absolute targets hold for the length generated: 121 frames are rounded up to 124 first.
  ASSERT_EQ(run_cli(sample + " --frames 121 --region left_upper=peak:0.03,collective:2.5 --out " + (d / "r.npy"), &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "left_upper      absolute      0.03000")) << out;
  EXPECT_TRUE(contains(out, "2.5000")) << out;
  EXPECT_EQ(read_npy(d / "r.npy").shape[0], 124u);
  EXPECT_EQ(run_cli(sample + " --effort-guidance nan --out " + (d / "x.npy"), &out), 1);
  EXPECT_EQ(run_cli(sample + " --region left_uper=0 --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "did you mean 'left_upper'?")) << out;
  EXPECT_EQ(run_cli(sample + " --scale -1 --out " + (d / "x.npy"), &out), 1);
  EXPECT_EQ(run_cli(sample + " --region left_upper=speed:3 --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "unknown metric 'speed'")) << out;
  EXPECT_EQ(run_cli(sample + " --frames 100000 --out " + (d / "x.npy"), &out), 1);
  EXPECT_EQ(run_cli(sample + " --guidance nan --out " + (d / "x.npy"), &out), 1);
  EXPECT_EQ(run_cli("sample --run " + (d / "nope") + " --prompt x --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "not a trained run folder")) << out;
  // An edit of a prepared clip: its caption is the prompt, the named region is scaled from its
  // own effort, the others are held, and the result is written (issue 25).
  const std::string clip = d / "data/new_joint_vecs/dataset-1_bow_old_001.npy";
  const std::string edit = "edit --run " + (d / "run") + " --motion " + clip + " --steps 4 --seed 3";
  ASSERT_EQ(run_cli(edit + " --region left_upper=1.5 --keep-unnamed --strength 0.5 --out " + (d / "e.npy") + " --bvh " +
                        (d / "e.bvh") + " --json",
                    &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "prompt from the clip's caption")) << out;
  EXPECT_TRUE(contains(out, "regions not named: their joints are")) << out;
  EXPECT_TRUE(contains(out, "\"untouched_distance_m\"")) << out;
  EXPECT_TRUE(std::filesystem::exists(d / "e.bvh"));
  EXPECT_EQ(read_npy(d / "e.npy").shape[1], 22u);
  // The edit protocol on two clips, one region each, against its schema.
  ASSERT_EQ(run_cli("eval edit --run " + (d / "run") + " --out " + (d / "eval") +
                        " --split all --limit 2 --steps 3 --regions left_upper --effort-term 1",
                    &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "  left_upper       2 ")) << out;
  EXPECT_EQ(test::file_schema_violation(d / "eval/edit.json", "edit"), "");
  EXPECT_EQ(run_cli("eval edit --run " + (d / "run") + " --out " + (d / "eval") + " --regions left_uper", &out), 1);
  EXPECT_TRUE(contains(out, "left_upper")) << out;  // the nearest region name
  // Transfer of the clip's effort onto another prompt, both ways; relative needs the source's text.
  const std::string transfer =
      "transfer --run " + (d / "run") + " --prompt \"a person walks\" --steps 3 --out " + (d / "t.npy") + " --from ";
  ASSERT_EQ(run_cli(transfer + clip + " --absolute", &out), 0) << out;
  EXPECT_TRUE(contains(out, "asked peak")) << out;
  ASSERT_EQ(run_cli(transfer + clip + " --relative", &out), 0) << out;
  EXPECT_TRUE(contains(out, "src usual")) << out;
  EXPECT_EQ(run_cli(transfer + (d / "m.npy") + " --relative", &out), 1);
  EXPECT_TRUE(contains(out, "give the source's text")) << out;
  EXPECT_EQ(run_cli(transfer + clip + " --region left_upper=2", &out), 1);
  // A joints file has no caption beside it: the prompt must be given.
  EXPECT_EQ(run_cli("edit --run " + (d / "run") + " --motion " + (d / "m.npy") + " --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "give the motion's text with --prompt")) << out;
  EXPECT_EQ(run_cli(edit + " --strength 2 --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "--strength")) << out;
  EXPECT_EQ(
      run_cli("edit --run " + (d / "run") + " --prompt x --motion " + (d / "nothing.bvh") + " --out " + (d / "x.npy"),
              &out),
      1);
  EXPECT_TRUE(contains(out, "no such motion file")) << out;
  // A sampling setting can be changed for one command; a model setting or a bad value cannot.
  EXPECT_EQ(
      run_cli(sample + " --region left_upper=1.2 --effort-term 1 sampling.effort_term_from=0.5 --out " + (d / "x.npy"),
              &out),
      0)
      << out;
  EXPECT_EQ(run_cli(sample + " denoiser.layers=9 --out " + (d / "x.npy"), &out), 1);
  EXPECT_TRUE(contains(out, "only sampling.* settings")) << out;
  EXPECT_EQ(run_cli(sample + " sampling.effort_term_from=2 --out " + (d / "x.npy"), &out), 2);  // a config error
  EXPECT_TRUE(contains(out, "sampling.effort_term_from: value 2 out of range: expected number in [0, 1]")) << out;
  EXPECT_EQ(run_cli("train " + exp + tiny + " --stage vea --run-dir " + (d / "run2"), &out), 1);
  // dim 64 is not a multiple of 3 heads: refused before any training.
  EXPECT_EQ(run_cli("train " + exp + tiny + " denoiser.dim=64 denoiser.heads=3 --run-dir " + (d / "run3"), &out), 1);
  EXPECT_TRUE(contains(out, "multiple of heads")) << out;
}

TEST(TrainSampleCli, AdverbBaselineKnowsItsAdverbsAndWritesItsYardstick) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli("data prepare --source " + test::samples() + " --out " + (d / "data"), &out), 0) << out;
  std::string exp = std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml";
  // A whole map as the value replaces the section, dropping the EMA's `metrics:`.
  std::string tiny = " data.root=" + (d / "data") +
                     " 'conditioning={type: adverb_text}' denoiser.dim=32 text.dim=16 train.vae.steps=2"
                     " train.denoiser.steps=2 train.vae.batch_size=4 train.denoiser.batch_size=4 train.crop_frames=48";
  ASSERT_EQ(run_cli("train " + exp + tiny + " --run-dir " + (d / "run"), &out), 0) << out;
  // The sampler phrases 0.7 .. 1.3 as adverbs; the vocabulary must hold them although the
  // captions fitted at speed 1.0 carry none.
  ASSERT_EQ(run_cli("text vocab --run " + (d / "run") + " 'extremely slowly, very fast'", &out), 0) << out;
  // The yardstick is written beside the weights (the sample clips' training split has no content
  // with 3 clips, so only the overall median; tests/unit/data_test.cpp covers the per-content ones).
  EXPECT_TRUE(contains(read_file(d / "run/content_speed.yaml"), "overall: "))
      << read_file(d / "run/content_speed.yaml");
}

TEST(TrainSampleCli, CaptionDropoutDropsTheConfiguredShareOfRows) {
  const std::string& data = test::prepared_sample_data();
  std::string exp = std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml";
  std::string tiny =
      " data.root=" + data +
      " denoiser.dim=32 text.dim=16 train.vae.steps=2 train.vae.batch_size=4 train.crop_frames=48"
      " train.denoiser.steps=40 train.denoiser.batch_size=8 train.denoiser.log_every=1 train.denoiser.val_every=1000"
      " train.denoiser.checkpoint_every=1000";
  auto dropped_share = [&](const std::string& rate, const std::string& dir) {
    std::string out;
    EXPECT_EQ(run_cli("train " + exp + tiny + " train.caption_dropout=" + rate + " --run-dir " + dir, &out), 0) << out;
    std::istringstream in(read_file(dir + "/denoiser/metrics.jsonl"));
    std::string line;
    double sum = 0;
    int steps = 0;
    while (std::getline(in, line)) {
      auto k = line.find("\"captions_dropped\":");
      if (k == std::string::npos) continue;
      sum += std::stod(line.substr(k + 19));
      ++steps;
    }
    EXPECT_EQ(steps, 40) << dir;
    return sum / std::max(1, steps);
  };
  test::TempDir d;
  EXPECT_EQ(dropped_share("0", d / "none"), 0.0);
  EXPECT_EQ(dropped_share("1", d / "all"), 1.0);
  // 320 rows at p = 0.5: four binomial standard deviations are 0.11.
  EXPECT_NEAR(dropped_share("0.5", d / "half"), 0.5, 0.11);
}

}  // namespace
}  // namespace effort
