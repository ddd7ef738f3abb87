// `effort sweep --run-dir` end to end on the real sample clips with tiny models: points train
// in parallel, a failing point is reported without stopping the others, finished points are
// skipped, an interrupted sweep resumes, and --eval runs protocols that the report tabulates.
#include <gtest/gtest.h>
#include <signal.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "framework/core/json.h"
#include "framework/eval/report.h"
#include "framework/motion/npy.h"
#include "tests/json_schema.h"
#include "tests/test_support.h"

namespace effort {
namespace {

namespace fs = std::filesystem;
using test::run_cli;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::string tiny_sweep(const std::string& data, const std::string& runs) {
  return "base: " + std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml\nname: tiny\ndata: {root: " + data +
         "}\ndenoiser: {dim: 32}\ntext: {dim: 16}\n"
         "train:\n  crop_frames: 48\n  vae: {steps: 6, batch_size: 4, checkpoint_every: 3}\n  denoiser: {steps: 6, "
         "batch_size: 4, checkpoint_every: 3}\n"
         "sweep:\n  mode: list\n  runs:\n" +
         runs;
}

std::string status_of(const std::string& record, const std::string& point) {
  YAML::Node j = YAML::LoadFile(record);
  for (const auto& p : j["points"])
    if (p["name"].as<std::string>() == point) return p["status"].as<std::string>();
  return "absent";
}

TEST(SweepCli, RunsSkipsReportsFailuresAndEvaluates) {
  test::TempDir d;
  const std::string& data = test::prepared_sample_data();
  test::write_text(d / "sweep.yaml",
                   tiny_sweep(data,
                              "    - {name: ema, set: {conditioning.type: ema}}\n"
                              "    - {name: missing_data, set: {data.root: " +
                                  (d / "no-such-data") +
                                  "}}\n"
                                  "    - {name: adverb, set: {conditioning: {type: adverb_text}}}\n"));
  test::write_text(d / "prompts.yaml", "upper: [a person waves both hands]\n");
  std::string out;
  const std::string sweep = "sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "runs");
  EXPECT_EQ(run_cli(sweep + " --jobs 2", &out), 1) << out;  // one point failed
  EXPECT_TRUE(contains(out, "missing_data failed")) << out;
  EXPECT_TRUE(contains(out, "no-such-data")) << out;  // the reason, from the point's log
  for (const char* p : {"ema", "adverb"}) {
    EXPECT_TRUE(fs::exists(d / "runs/" + p + "/finished.json")) << p;
    EXPECT_TRUE(fs::exists(d / "runs/" + p + "/denoiser/best/model.pt")) << p;
    EXPECT_EQ(status_of(d / "runs/sweep.json", p), "finished");
    // The point's resolved config is saved beside it and trains on its own.
    EXPECT_TRUE(contains(read_file(d / "runs/" + p + "/point.yaml"),
                         "type: " + std::string(p[0] == 'e' ? "ema" : "adverb_text")));
  }
  EXPECT_EQ(status_of(d / "runs/sweep.json", "missing_data"), "failed");
  EXPECT_TRUE(contains(out, "denoiser 6")) << out;  // the summary table's steps column

  // The same command again: finished points are not trained again; --only picks points.
  const std::string log_before = read_file(d / "runs/ema/train.log");
  EXPECT_EQ(run_cli(sweep + " --only ema,adverb", &out), 0) << out;
  EXPECT_TRUE(contains(out, "already finished")) << out;
  EXPECT_EQ(read_file(d / "runs/ema/train.log"), log_before);
  EXPECT_EQ(status_of(d / "runs/sweep.json", "missing_data"), "failed");  // left out by --only, kept as recorded
  EXPECT_NE(run_cli(sweep + " --only emma", &out), 0) << out;
  EXPECT_TRUE(contains(out, "did you mean 'ema'")) << out;
  EXPECT_NE(run_cli(sweep + " --eval fid", &out), 0) << out;
  EXPECT_TRUE(contains(out, "not an evaluation protocol")) << out;

  // Evaluations of finished points, reduced (1 seed, 2 DDIM steps, one prompt), then the report.
  EXPECT_EQ(run_cli(sweep +
                        " --only ema,adverb --jobs 2 --eval consistency,modulation --eval-seeds 1 --eval-steps 2 "
                        "--eval-prompts " +
                        (d / "prompts.yaml"),
                    &out),
            0)
      << out;
  for (const char* p : {"ema", "adverb"}) {
    EXPECT_TRUE(fs::exists(d / "runs/" + p + "/eval/consistency.json")) << p;
    EXPECT_TRUE(fs::exists(d / "runs/" + p + "/eval/modulation.json")) << p;
    EXPECT_TRUE(fs::exists(d / "runs/" + p + "/eval/trends/01-a-person-waves-both-hands.png")) << p;
  }
  YAML::Node c = YAML::LoadFile(d / "runs/ema/eval/consistency.json");
  EXPECT_EQ(c["per_prompt"].size(), 1u);
  EXPECT_EQ(c["per_prompt"][0]["samples"].size(), 7u);  // 7 scales x 1 seed
  // Every file the sweep wrote has the shape its schema states (tests/schemas/).
  using test::file_schema_violation;
  EXPECT_EQ(file_schema_violation(d / "runs/sweep.json", "sweep"), "");
  for (const char* p : {"ema", "adverb"}) {
    EXPECT_EQ(file_schema_violation(d / "runs/" + p + "/finished.json", "finished"), "");
    EXPECT_EQ(file_schema_violation(d / "runs/" + p + "/denoiser/metrics.jsonl", "metrics_line"), "");
    EXPECT_EQ(file_schema_violation(d / "runs/" + p + "/vae/metrics.jsonl", "metrics_line"), "");
    EXPECT_EQ(file_schema_violation(d / "runs/" + p + "/eval/consistency.json", "consistency"), "");
    EXPECT_EQ(file_schema_violation(d / "runs/" + p + "/eval/modulation.json", "modulation"), "");
  }
  EXPECT_EQ(test::schema_violation(parse_json(sweep_report_json(d / "runs"), "report"), test::schema("sweep_report")),
            "");
  EXPECT_EQ(run_cli("eval report --sweep " + (d / "runs"), &out), 0) << out;
  EXPECT_TRUE(contains(out, "| ema | ")) << out;
  EXPECT_TRUE(contains(out, "of 6 pass")) << out;

  // Bad evaluation input is named, not guessed at.
  EXPECT_NE(run_cli("eval effort-mae --run " + (d / "runs/ema") + " --out " + (d / "ev") + " --split tset", &out), 0);
  EXPECT_TRUE(contains(out, "'tset' is not one of: dev (= val), test, comp, train, val, all")) << out;
  EXPECT_NE(run_cli("eval report --sweep " + (d / "nowhere"), &out), 0);
  EXPECT_TRUE(contains(out, "no sweep record here")) << out;
  EXPECT_NE(run_cli("eval consistency --run " + (d / "runs/ema") + " --out " + (d / "ev") + " --prompts " +
                        (d / "sweep.yaml"),
                    &out),
            0);
  EXPECT_TRUE(contains(out, "sweep.yaml")) << out;

  // --nproc reaches `effort train`: the point trains on two ranks.
  EXPECT_EQ(run_cli("sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "np2") + " --only ema --nproc 2", &out), 0)
      << out;
  EXPECT_TRUE(contains(read_file(d / "np2/ema/train.log"), "launching 2 rank(s)"))
      << read_file(d / "np2/ema/train.log");
  EXPECT_TRUE(fs::exists(d / "np2/ema/finished.json"));

  // A point whose folder holds another config is refused, not silently mixed.
  test::write_text(d / "runs/adverb/point.yaml", "something else\n");
  EXPECT_EQ(run_cli(sweep + " --only adverb", &out), 1) << out;
  EXPECT_TRUE(contains(out, "holds a different config")) << out;
}

TEST(SweepCli, AnInterruptedSweepResumesWhereItStopped) {
  test::TempDir d;
  const std::string& data = test::prepared_sample_data();
  // Enough steps that the sweep is still training when it is stopped.
  std::string yaml =
      tiny_sweep(data, "    - {name: long, set: {train.vae.steps: 120, train.vae.checkpoint_every: 10}}\n");
  test::write_text(d / "sweep.yaml", yaml);
  const std::string sweep = std::string(EFFORT_BINARY) + " sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "runs");
  std::string pid_text;
  ASSERT_EQ(test::run_command("(" + sweep + " > " + (d / "first.log") + " 2>&1 & echo $!)", &pid_text), 0);
  const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(d / "runs/long/vae/ckpt-00000010/model.pt") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(fs::exists(d / "runs/long/vae/ckpt-00000010/model.pt")) << read_file(d / "first.log");
  ::kill(pid, SIGTERM);
  // The sweep stops its job and writes its record before it exits (the job has 30 s to stop).
  auto stop_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (::kill(pid, 0) == 0 && std::chrono::steady_clock::now() < stop_deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_NE(::kill(pid, 0), 0) << "the sweep did not stop within 60 s of SIGTERM";
  std::string first = read_file(d / "first.log");
  EXPECT_TRUE(contains(first, "interrupted")) << first;
  EXPECT_EQ(status_of(d / "runs/sweep.json", "long"), "interrupted");
  EXPECT_FALSE(fs::exists(d / "runs/long/finished.json"));
  std::string out;
  ASSERT_EQ(run_cli("sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "runs"), &out), 0) << out;
  EXPECT_TRUE(contains(out, "resuming long")) << out;
  EXPECT_EQ(status_of(d / "runs/sweep.json", "long"), "finished");
  // The training log shows the resumed run picking up a checkpoint, not starting over.
  EXPECT_TRUE(contains(read_file(d / "runs/long/train.log"), "vae: resumed from"))
      << read_file(d / "runs/long/train.log");
}

}  // namespace
}  // namespace effort
