// `effort train-evaluator` and `effort eval standard` end to end on the real sample clips, with a
// tiny generator and a tiny evaluator trained in the test; and each class of bad input refused.
#include <gtest/gtest.h>

#include "framework/core/file_io.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>

#include "framework/motion/humanml3d.h"
#include "framework/motion/joints.h"
#include "framework/motion/npy.h"
#include "tests/json_schema.h"
#include "tests/test_support.h"

namespace effort {
namespace {

using test::run_cli;

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

const std::string kTinyEvaluator =
    " evaluator.hidden=16 evaluator.word_dim=8 evaluator.embed=4 train.evaluator.batch_size=8 "
    "train.evaluator.checkpoint_every=2"
    " train.evaluator.val_every=2 train.evaluator.log_every=1 train.evaluator.warmup=5 train.evaluator.lr=3e-3 "
    "--threads 1";

TEST(StandardEvalCli, TrainsAnEvaluatorAndScoresATinyRunWithAndWithoutTheTerm) {
  test::TempDir d;
  const std::string data = test::prepared_sample_data(), src = EFFORT_SOURCE_DIR;
  std::string out;
  ASSERT_EQ(run_cli("train " + src + "/experiments/quickstart.yaml data.root=" + data +
                        " denoiser.dim=32 text.dim=16 train.vae.steps=4 train.denoiser.steps=4 train.vae.batch_size=4"
                        " train.denoiser.batch_size=4 train.crop_frames=48 train.threads=1 --run-dir " +
                        (d / "run"),
                    &out),
            0)
      << out;
  const std::string ev = d / "ev", exp = src + "/experiments/evaluator.yaml data.root=" + data;
  ASSERT_EQ(run_cli("train-evaluator " + exp + " data.augmented=true train.evaluator.steps=60" + kTinyEvaluator +
                        " --run-dir " + ev,
                    &out),
            0)
      << out;
  // The sample clips' test split has one clip: the report says it falls back, and on what.
  EXPECT_TRUE(contains(out, "fewer than 2 usable test clips")) << out;
  EXPECT_TRUE(contains(out, "real clips only")) << out;      // data.augmented=true is overridden
  EXPECT_TRUE(contains(out, "[train]: 10 motions")) << out;  // the 10 original training clips, no copies
  for (const char* f : {"/evaluator.json", "/config.yaml", "/Mean.npy", "/Std.npy", "/evaluator_vocab.txt",
                        "/evaluator/metrics.jsonl", "/evaluator/best/model.pt"})
    EXPECT_TRUE(std::filesystem::exists(ev + f)) << f;
  EXPECT_EQ(test::file_schema_violation(ev + "/evaluator.json", "evaluator"), "");
  EXPECT_EQ(test::file_schema_violation(ev + "/evaluator/metrics.jsonl", "metrics_line"), "");
  YAML::Node report = YAML::LoadFile(ev + "/evaluator.json");
  EXPECT_EQ(report["steps"].as<int>(), 60);
  const double top3 = report["real"]["top3"]["mean"].as<double>();
  EXPECT_TRUE(top3 >= 0 && top3 <= 1) << top3;
  EXPECT_TRUE(report["retrieval"]["labelled"].as<bool>());
  // Resuming continues from the last checkpoint, not from scratch.
  ASSERT_EQ(run_cli("train-evaluator " + exp + " train.evaluator.steps=62" + kTinyEvaluator + " --run-dir " + ev, &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "resumed from")) << out;
  EXPECT_EQ(YAML::LoadFile(ev + "/evaluator.json")["steps"].as<int>(), 62);

  const std::string standard = "eval standard --run " + (d / "run") + " --evaluator " + ev +
                               " --split all --repeats 2 --mm-captions 2 --mm-samples 3 --steps 2 --threads 1";
  ASSERT_EQ(run_cli(standard + " --out " + (d / "out"), &out), 0) << out;
  EXPECT_EQ(test::file_schema_violation(d / "out/standard.json", "standard"), "");
  YAML::Node j = YAML::LoadFile(d / "out/standard.json");
  EXPECT_EQ(j["requests"].as<std::string>(), "own-effort");
  EXPECT_EQ(j["seeds"].as<int>(), 2);
  const int clips = j["clips"].as<int>();
  EXPECT_GE(clips, 10);
  ASSERT_EQ(j["rows"].size(), 4u);  // real, VAE reconstruction, term 0, term 1
  EXPECT_EQ(j["rows"][0]["name"].as<std::string>(), "real clips vs themselves");
  // The evaluator has learned the real clips' captions: a text finds its own motion well above
  // chance (a mispairing of texts and motions would not).
  EXPECT_GT(j["rows"][0]["top1"]["mean"].as<double>(), 2.0 / j["r_precision_batch"].as<double>());
  EXPECT_NEAR(j["rows"][0]["fid"]["mean"].as<double>(), 0.0, 1e-6);  // a set against itself
  EXPECT_GT(j["rows"][0]["fid_resampled"]["mean"].as<double>(), 0.0);
  EXPECT_TRUE(j["rows"][2]["fid_resampled"].IsNull());
  EXPECT_EQ(j["rows"][1]["name"].as<std::string>(), "VAE reconstruction");
  EXPECT_EQ(j["rows"][2]["effort_term"].as<std::string>(), "0.00");
  EXPECT_EQ(j["rows"][3]["effort_term"].as<std::string>(), "1.00");
  for (const auto& row : j["rows"]) {
    EXPECT_EQ(row["motions"].as<int>(), clips);
    EXPECT_TRUE(std::isfinite(row["fid"]["mean"].as<double>()));
    EXPECT_GE(row["fid"]["mean"].as<double>(), -1e-6);
    const double t1 = row["top1"]["mean"].as<double>(), t3 = row["top3"]["mean"].as<double>();
    EXPECT_TRUE(t1 >= 0 && t1 <= t3 && t3 <= 1) << t1 << " " << t3;
    EXPECT_GT(row["diversity"]["mean"].as<double>(), 0);
    EXPECT_GE(row["plausibility"]["jerk"]["mean"].as<double>(), 0);
  }
  // Generated rows carry MultiModality and the effort error of the same motions; the real rows do not.
  EXPECT_TRUE(j["rows"][0]["multimodality"].IsNull());
  EXPECT_GT(j["rows"][2]["multimodality"]["mean"].as<double>(), 0);
  EXPECT_TRUE(j["rows"][1]["effort_mae"].IsNull());
  EXPECT_GT(j["rows"][2]["effort_mae"]["peak"]["mean"].as<double>(), 0);
  // The term steers toward the clips' own effort: its error is lower (4 tiny DDIM steps, 2 seeds).
  EXPECT_LT(j["rows"][3]["effort_mae"]["peak"]["mean"].as<double>(),
            j["rows"][2]["effort_mae"]["peak"]["mean"].as<double>());
  // Caption-only requests name nothing, so one generated row and no effort error.
  ASSERT_EQ(run_cli(standard + " --requests caption --seeds 1 --out " + (d / "cap"), &out), 0) << out;
  YAML::Node c = YAML::LoadFile(d / "cap/standard.json");
  ASSERT_EQ(c["rows"].size(), 3u);
  EXPECT_TRUE(c["rows"][2]["effort_mae"].IsNull());
  // Two samples of every request pooled into one set of twice the motions.
  ASSERT_EQ(run_cli(standard + " --requests caption --samples-per-request 2 --out " + (d / "cap2"), &out), 0) << out;
  YAML::Node c2 = YAML::LoadFile(d / "cap2/standard.json");
  EXPECT_EQ(c2["rows"][2]["motions"].as<int>(), 2 * clips);
  EXPECT_TRUE(contains(c2["rows"][2]["name"].as<std::string>(), "2 samples per request"));
  EXPECT_EQ(run_cli(standard + " --samples-per-request 2 --seeds 1 --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--samples-per-request")) << out;

  // Every row carries the metrics a learned evaluator cannot be blind to, and the floor is absent
  // where the scored split (all) leaves no other split to draw it from.
  EXPECT_TRUE(j["floor"].IsNull());
  for (const auto& row : j["rows"]) {
    // A Frechet distance is not negative but for rounding, relative to the traces of 66 and 32
    // standardised dimensions.
    EXPECT_GE(row["fid_k"]["mean"].as<double>(), -1e-4);
    EXPECT_GE(row["fid_g"]["mean"].as<double>(), -1e-4);
    EXPECT_GE(row["plausibility"]["pfc"]["mean"].as<double>(), 0.0);
  }
  EXPECT_NEAR(j["rows"][0]["fid_k"]["mean"].as<double>(), 0.0, 1e-4);  // the real set against itself

  // Another system's motions: a folder of joints and features files with captions.tsv, scored
  // like a generated row beside the real ones; with a floor from another split.
  const std::string folder = d / "other-system";
  std::filesystem::create_directories(folder);
  std::string tsv;
  int k = 0;
  for (const auto& e : std::filesystem::directory_iterator(data + "/new_joint_vecs")) {
    if (k == 3) break;
    const NdArray f = read_npy(e.path().string());
    const std::string name = "m" + std::to_string(k);
    if (k == 0)
      write_npy(folder + "/" + name + ".npy", to_array(hml::recover_from_ric(f)));  // joints
    else
      write_npy(folder + "/" + name + ".npy", f);  // HumanML3D features
    tsv += name + "\t" + (k == 1 ? "a person kicks forward" : "a person dashes forward") + "\n";
    ++k;
  }
  test::write_text(folder + "/captions.tsv", tsv);
  const std::string motions = "eval standard --motions " + folder + " --evaluator " + ev +
                              " --split train --floor-split all --floor-draws 2 --repeats 2 --threads 1";
  ASSERT_EQ(run_cli(motions + " --out " + (d / "m"), &out), 0) << out;
  EXPECT_EQ(test::file_schema_violation(d / "m/standard.json", "standard"), "");
  YAML::Node m = YAML::LoadFile(d / "m/standard.json");
  ASSERT_EQ(m["rows"].size(), 2u);
  EXPECT_EQ(m["rows"][1]["name"].as<std::string>(), "other-system");
  EXPECT_EQ(m["rows"][1]["motions"].as<int>(), 3);
  EXPECT_EQ(m["floor"]["draws"].as<int>(), 2);
  EXPECT_GT(m["floor"]["row"]["fid"]["mean"].as<double>(), 0.0);
  test::write_text(folder + "/captions.tsv", "m0\ta person kicks forward\nm1\ta person dashes forward\n");
  EXPECT_EQ(run_cli(motions + " --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "m2.npy") && contains(out, "has no caption")) << out;
  EXPECT_EQ(run_cli(motions + " --seeds 3 --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--seeds: does not apply to --motions")) << out;
  EXPECT_EQ(run_cli(motions + " --floor-split train --split train --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--floor-split")) << out;

  // Calibration: the real clips after every rung of the ladder, with the checks per metric.
  const std::string calibrate = "eval calibrate --evaluator " + ev +
                                " --split train --limit 6 --floor-split all --floor-draws 2 --repeats 1 --threads 1";
  ASSERT_EQ(run_cli(calibrate + " --out " + (d / "cal"), &out), 0) << out;
  EXPECT_EQ(test::file_schema_violation(d / "cal/calibration.json", "calibration"), "");
  YAML::Node cal = YAML::LoadFile(d / "cal/calibration.json");
  EXPECT_EQ(cal["clips"].as<int>(), 6);
  EXPECT_EQ(cal["rows"].size(), 22u + 3);     // the joint ladder, two caption swaps, the lookup generator
  EXPECT_EQ(cal["sanity"].size(), 2u);        // the real clips, and the same through joints and back
  EXPECT_EQ(cal["checks"].size(), 12u * 12);  // every metric against every family
  // 5 cm of joint noise: the joints' kinetic descriptors are far from the real clips'.
  for (const auto& r : cal["rows"]) {
    if (r["level"].as<std::string>() == "5.0 cm") {
      EXPECT_GT(r["row"]["fid_k"]["mean"].as<double>(), cal["sanity"][1]["fid_k"]["mean"].as<double>());
    }
  }
  EXPECT_TRUE(contains(out, "what each metric sees")) << out;
  EXPECT_EQ(run_cli(calibrate + " --floor-split train --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--floor-split")) << out;
  EXPECT_EQ(run_cli(calibrate + " model.dim=3 --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "unexpected argument")) << out;

  // Training seeds of one recipe: each run's rows and an aggregate over the runs, then two such
  // results compared metric by metric.
  ASSERT_EQ(run_cli("train " + src + "/experiments/quickstart.yaml data.root=" + data +
                        " seed=2 denoiser.dim=32 text.dim=16 train.vae.steps=4 train.denoiser.steps=4"
                        " train.vae.batch_size=4 train.denoiser.batch_size=4 train.crop_frames=48 train.threads=1"
                        " --run-dir " +
                        (d / "run2"),
                    &out),
            0)
      << out;
  const std::string runs = "eval standard --runs " + (d / "run") + "," + (d / "run2") + " --evaluator " + ev +
                           " --split all --repeats 2 --seeds 2 --mm-captions 2 --mm-samples 3 --steps 2 --threads 1"
                           " --requests caption";
  ASSERT_EQ(run_cli(runs + " --out " + (d / "seeds"), &out), 0) << out;
  EXPECT_EQ(test::file_schema_violation(d / "seeds/standard.json", "standard"), "");
  YAML::Node sd = YAML::LoadFile(d / "seeds/standard.json");
  // real; each run's reconstruction and generated row; an aggregate of each.
  ASSERT_EQ(sd["rows"].size(), 1u + 2 * 2 + 2);
  const YAML::Node agg = sd["rows"][sd["rows"].size() - 1];
  EXPECT_EQ(agg["training_seeds"].as<int>(), 2);
  EXPECT_EQ(agg["fid"]["n"].as<int>(), 2);
  const double f1 = sd["rows"][2]["fid"]["mean"].as<double>(), f2 = sd["rows"][4]["fid"]["mean"].as<double>();
  EXPECT_NEAR(agg["fid"]["mean"].as<double>(), (f1 + f2) / 2, 1e-9);
  EXPECT_TRUE(contains(sd["rows"][2]["name"].as<std::string>(), "run: ")) << sd["rows"][2]["name"];
  ASSERT_EQ(run_cli("eval report --compare " + (d / "seeds/standard.json") + "," + (d / "seeds/standard.json"), &out),
            0)
      << out;
  EXPECT_TRUE(contains(out, "| fid |") && contains(out, "not separated at this sample size")) << out;
  // The chart of the aggregate row: a PNG, and one label per file.
  const std::string both = (d / "seeds/standard.json") + "," + (d / "seeds/standard.json");
  ASSERT_EQ(run_cli("eval report --compare " + both + " --chart " + (d / "chart.png") + " --labels A,B --row \"" +
                        agg["name"].as<std::string>() + "\"",
                    &out),
            0)
      << out;
  EXPECT_EQ(read_file(d / "chart.png").substr(1, 3), "PNG");
  EXPECT_EQ(run_cli("eval report --compare " + both + " --chart " + (d / "c2.png") + " --labels A", &out), 1);
  EXPECT_TRUE(contains(out, "one label per --compare file")) << out;
  EXPECT_EQ(run_cli("eval report --compare " + (d / "seeds/standard.json"), &out), 1);
  EXPECT_TRUE(contains(out, "expected standard.json files")) << out;
  // Rows by effort term: these caption-only requests have a generated row at term 0 only (A's
  // against B's; one result at one term twice would be a row against itself).
  ASSERT_EQ(run_cli("eval report --compare " + both + " --terms 0,0 --json", &out), 0) << out;
  EXPECT_TRUE(contains(out, "\"fid\"") && !contains(out, "effort_mae") &&
              contains(out, "generated, effort term 0.00") && !contains(out, "VAE reconstruction"))
      << out;
  EXPECT_EQ(run_cli("eval report --compare " + (d / "seeds/standard.json") + " --terms 0,0", &out), 1);
  EXPECT_TRUE(contains(out, "a row with itself")) << out;
  EXPECT_EQ(run_cli("eval report --compare " + both + " --terms 0,0 --chart " + (d / "c3.png"), &out), 1);
  EXPECT_TRUE(contains(out, "without --chart")) << out;
  EXPECT_EQ(run_cli("eval report --sweep " + (d / "seeds") + " --terms 0,1", &out), 1);
  EXPECT_TRUE(contains(out, "goes with --compare")) << out;
  EXPECT_EQ(run_cli("eval report --compare " + (d / "seeds/standard.json") + " --terms 0,1", &out), 1);
  EXPECT_TRUE(contains(out, "at effort term 1.00")) << out;
  EXPECT_EQ(run_cli("eval report --compare " + (d / "seeds/standard.json") + " --terms 0", &out), 1);
  EXPECT_TRUE(contains(out, "--terms") && contains(out, "A_TERM,B_TERM")) << out;
  EXPECT_EQ(run_cli("eval report --compare " + (d / "seeds/standard.json") + " --terms 0,x", &out), 1);
  EXPECT_TRUE(contains(out, "--terms")) << out;
  EXPECT_EQ(run_cli("eval report --compare " + (d / "out/standard.json") + "," + (d / "seeds/standard.json"), &out), 1);
  EXPECT_TRUE(contains(out, "no generated row over training seeds in common")) << out;
  EXPECT_EQ(run_cli("eval standard --runs " + (d / "run") + " --evaluator " + ev + " --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "at least 2 runs")) << out;

  // Bad input: each named.
  EXPECT_EQ(run_cli(standard + " --requests twice --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--requests") && contains(out, "own-effort")) << out;
  EXPECT_EQ(run_cli(standard + " --seeds 3 --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--seeds")) << out;
  EXPECT_EQ(run_cli(standard + " --effort-term 2 --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "effort_term")) << out;
  EXPECT_EQ(run_cli(standard + " --effort-term x --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--effort-term")) << out;
  EXPECT_EQ(
      run_cli("eval standard --run " + (d / "run") + " --evaluator " + (d / "run") + " --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "evaluator") && contains(out, "missing")) << out;
  EXPECT_EQ(
      run_cli("eval standard --run " + (d / "run") + " --evaluator " + ev + " --split nowhere --out " + (d / "bad"),
              &out),
      1);
  EXPECT_TRUE(contains(out, "--split") && contains(out, "dev (= val), test, comp")) << out;
  EXPECT_EQ(run_cli(standard + " --floor-split all --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "--floor-split")) << out;
  EXPECT_EQ(run_cli("eval standard --evaluator " + ev + " --out " + (d / "bad"), &out), 1);
  EXPECT_TRUE(contains(out, "exactly one of --run")) << out;
  // Sampling settings can be overridden for an evaluation, nothing else of the trained run.
  EXPECT_NE(run_cli(standard + " --out " + (d / "bad") + " model.dim=8", &out), 0);
  EXPECT_TRUE(contains(out, "only sampling.* settings can be changed on a trained run")) << out;
  EXPECT_NE(run_cli(standard + " --out " + (d / "bad") + " sampling.effort_term_peak_softness=3", &out), 0);
  EXPECT_TRUE(contains(out, "effort_term_peak_softness")) << out;
  EXPECT_FALSE(std::filesystem::exists(d / "bad/standard.json"));
}

TEST(StandardEvalCli, TrainEvaluatorRefusesBadConfigAndInput) {
  test::TempDir d;
  const std::string data = test::prepared_sample_data(),
                    exp = std::string(EFFORT_SOURCE_DIR) + "/experiments/evaluator.yaml";
  std::string out;
  // Out of range, unknown plugin, unknown key: config errors (exit 2) naming the field.
  EXPECT_EQ(run_cli("train-evaluator " + exp + " data.root=" + data + " evaluator.temperature=0 --run-dir " + (d / "a"),
                    &out),
            2);
  EXPECT_TRUE(contains(out, "evaluator.temperature")) << out;
  EXPECT_EQ(run_cli("train-evaluator " + exp + " data.root=" + data + " evaluator.type=clip_gru --run-dir " + (d / "a"),
                    &out),
            2);
  EXPECT_TRUE(contains(out, "contrastive_gru")) << out;
  EXPECT_EQ(
      run_cli("train-evaluator " + exp + " data.root=" + data + " train.evaluator.batch_size=1 --run-dir " + (d / "a"),
              &out),
      2);
  EXPECT_TRUE(contains(out, "train.evaluator.batch_size")) << out;
  EXPECT_EQ(run_cli("train-evaluator " + exp + " data.root=" + (d / "nowhere") + " --run-dir " + (d / "a"), &out), 1);
  EXPECT_TRUE(contains(out, "does not exist")) << out;
  EXPECT_EQ(run_cli("train-evaluator " + exp + " data.root=" + data + " --resume maybe --run-dir " + (d / "a"), &out),
            1);
  EXPECT_TRUE(contains(out, "--resume")) << out;
  // A damaged vocabulary is named, not read as words.
  ASSERT_EQ(run_cli("train-evaluator " + exp + " data.root=" + data + " train.evaluator.steps=2" + kTinyEvaluator +
                        " --run-dir " + (d / "b"),
                    &out),
            0)
      << out;
  test::write_text(d / "b/evaluator_vocab.txt", "hello\nworld\n");
  EXPECT_EQ(run_cli("train-evaluator " + exp + " data.root=" + data + " train.evaluator.steps=3" + kTinyEvaluator +
                        " --run-dir " + (d / "b"),
                    &out),
            1);
  EXPECT_TRUE(contains(out, "evaluator_vocab.txt") && contains(out, "not an evaluator vocabulary")) << out;
}

}  // namespace
}  // namespace effort
