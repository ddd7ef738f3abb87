// `effort distill` end to end at the tiny size: a student that samples at 1, 2 and 4 steps and
// refuses other step counts and guidance weights, that resumes bit-identically, that edits,
// transfers and is scored like any run, and the inputs a distillation refuses.
#include <gtest/gtest.h>

#include <filesystem>

#include "framework/core/file_io.h"
#include "tests/test_support.h"
#include "tests/torch/saved_weights.h"

namespace effort {
namespace {

namespace fs = std::filesystem;
using test::run_cli;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// A tiny teacher trained once for the binary.
const std::string& teacher() {
  static test::TempDir* dir = nullptr;
  static std::string run;
  if (!dir) {
    dir = new test::TempDir();
    run = *dir / "teacher";
    std::string out;
    if (run_cli("train " + std::string(EFFORT_SOURCE_DIR) +
                    "/experiments/quickstart.yaml data.root=" + test::prepared_sample_data() +
                    " denoiser.dim=32 text.dim=16 train.vae.steps=6 train.denoiser.steps=6 train.vae.batch_size=4"
                    " train.denoiser.batch_size=4 train.crop_frames=48 train.threads=1 --run-dir " +
                    run,
                &out) != 0)
      ADD_FAILURE() << out;
  }
  return run;
}

std::string distill_args(const std::string& run, long steps, const std::string& extra = "") {
  return "distill --run " + teacher() + " --run-dir " + run + " train.distill.steps=" + std::to_string(steps) +
         " train.distill.batch_size=4 train.distill.checkpoint_every=3 train.distill.val_every=3 train.threads=1" +
         extra;
}

TEST(Distill, ATinyStudentSamplesAtOneTwoAndFourStepsAndRefusesOthers) {
  test::TempDir d;
  std::string out;
  const std::string student = d / "student";
  ASSERT_EQ(run_cli(distill_args(student, 6), &out), 0) << out;
  // The run records its teacher, by path and by the digest of the weights it learned from.
  const std::string recorded = read_file(student + "/teacher.yaml");
  EXPECT_TRUE(contains(recorded, "teacher: " + fs::absolute(teacher()).lexically_normal().string())) << recorded;
  EXPECT_TRUE(contains(recorded, "sha256: ")) << recorded;
  const std::string config = read_file(student + "/config.yaml");
  EXPECT_TRUE(contains(config, "guidance_input: true")) << config;
  EXPECT_TRUE(fs::exists(student + "/denoiser/best/model.pt"));

  const std::string sample = "sample --run " + student + " --prompt 'a person walks forward' --seed 3 --threads 1";
  std::vector<std::string> motions;
  for (int steps : {1, 2, 4}) {
    const std::string npy = d / ("s" + std::to_string(steps) + ".npy");
    ASSERT_EQ(run_cli(sample + " --steps " + std::to_string(steps) + " --out " + npy, &out), 0) << out;
    motions.push_back(read_file(npy));
  }
  EXPECT_NE(motions[0], motions[1]);
  EXPECT_NE(motions[1], motions[2]);
  // The run's default is its largest step count; a seed gives one motion.
  ASSERT_EQ(run_cli(sample + " --out " + (d / "default.npy"), &out), 0) << out;
  EXPECT_EQ(read_file(d / "default.npy"), motions[2]);
  // The fresh noise between steps: all of it by default, none at 0 (one step has no between).
  ASSERT_EQ(run_cli(sample + " --steps 4 sampling.consistency_noise=1 --out " + (d / "g1.npy"), &out), 0) << out;
  EXPECT_EQ(read_file(d / "g1.npy"), motions[2]);
  ASSERT_EQ(run_cli(sample + " --steps 4 sampling.consistency_noise=0 --out " + (d / "g0.npy"), &out), 0) << out;
  EXPECT_NE(read_file(d / "g0.npy"), motions[2]);
  ASSERT_EQ(run_cli(sample + " --steps 1 sampling.consistency_noise=0 --out " + (d / "g0-1.npy"), &out), 0) << out;
  EXPECT_EQ(read_file(d / "g0-1.npy"), motions[0]);
  EXPECT_NE(run_cli(sample + " sampling.consistency_noise=1.5 --out " + (d / "x.npy"), &out), 0);
  EXPECT_TRUE(contains(out, "consistency_noise")) << out;

  EXPECT_NE(run_cli(sample + " --steps 5 --out " + (d / "x.npy"), &out), 0);
  EXPECT_TRUE(contains(out, "steps: 5 is outside the allowed range [1, 4]")) << out;
  EXPECT_NE(run_cli(sample + " --guidance 9 --out " + (d / "x.npy"), &out), 0);
  EXPECT_TRUE(contains(out, "guidance: 9 is outside the allowed range [2, 8]")) << out;
  EXPECT_NE(run_cli(sample + " --effort-guidance 1 --out " + (d / "x.npy"), &out), 0);
  EXPECT_TRUE(contains(out, "effort_guidance")) << out;
}

TEST(Distill, AnInterruptedDistillationResumesBitIdentically) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli(distill_args(d / "straight", 6), &out), 0) << out;
  ASSERT_EQ(run_cli(distill_args(d / "resumed", 3), &out), 0) << out;
  ASSERT_EQ(run_cli(distill_args(d / "resumed", 6), &out), 0) << out;
  EXPECT_TRUE(contains(out, "distill: resumed from")) << out;
  // A teacher whose weights changed since is refused rather than resumed from.
  const std::string recorded = read_file(d / "resumed/teacher.yaml");
  const size_t at = recorded.find("sha256: ") + 8;
  const char other = recorded[at] == 'f' ? 'e' : 'f';
  test::write_text(d / "resumed/teacher.yaml", recorded.substr(0, at) + other + recorded.substr(at + 1));
  EXPECT_EQ(run_cli(distill_args(d / "resumed", 7), &out), 1);
  EXPECT_TRUE(contains(out, "the teacher's denoiser has changed since this distillation started")) << out;
  // The student and its EMA target alike, and the weights the run samples with.
  EXPECT_TRUE(test::identical_weights(d / "straight/distill/ckpt-00000006/model.pt",
                                      d / "resumed/distill/ckpt-00000006/model.pt"));
  EXPECT_TRUE(test::identical_weights(d / "straight/denoiser/best/model.pt", d / "resumed/denoiser/best/model.pt"));
}

TEST(Distill, OnTwoRanksTheStudentIsTheOneProcessStudent) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli(distill_args(d / "one", 4), &out), 0) << out;
  ASSERT_EQ(run_cli(distill_args(d / "two", 4) + " --nproc 2", &out), 0) << out;
  EXPECT_TRUE(contains(out, "distributed: 2 ranks over Gloo")) << out;
  EXPECT_TRUE(test::close_weights(d / "one/denoiser/best/model.pt", d / "two/denoiser/best/model.pt", 1e-4));
}

TEST(Distill, ATeacherSteppingWithTheEffortTermTeachesAnotherStudent) {
  test::TempDir d;
  std::string out;
  ASSERT_EQ(run_cli(distill_args(d / "plain", 3), &out), 0) << out;
  ASSERT_EQ(run_cli(distill_args(d / "steered", 3) + " --teacher-effort-term 1", &out), 0) << out;
  EXPECT_TRUE(contains(read_file(d / "steered/config.yaml"), "teacher_effort_term: 1"))
      << read_file(d / "steered/config.yaml");
  EXPECT_FALSE(test::close_weights(d / "plain/denoiser/best/model.pt", d / "steered/denoiser/best/model.pt", 1e-7));
  // Conditions of local control: a region's factor of 1 changes nothing; a range of them, the student.
  ASSERT_EQ(run_cli(distill_args(d / "unit", 3) + " distill.scaled_region_rows=1 distill.region_scale_max=1", &out), 0)
      << out;
  EXPECT_TRUE(test::identical_weights(d / "plain/denoiser/best/model.pt", d / "unit/denoiser/best/model.pt"));
  ASSERT_EQ(run_cli(distill_args(d / "scaled", 3) + " distill.scaled_region_rows=1", &out), 0) << out;
  EXPECT_FALSE(test::close_weights(d / "plain/denoiser/best/model.pt", d / "scaled/denoiser/best/model.pt", 1e-7));
  // A loss on the student's own effort against its condition.
  ASSERT_EQ(run_cli(distill_args(d / "effort_loss", 3) + " distill.effort_loss=1", &out), 0) << out;
  EXPECT_FALSE(test::close_weights(d / "plain/denoiser/best/model.pt", d / "effort_loss/denoiser/best/model.pt", 1e-7));
  EXPECT_EQ(run_cli(distill_args(d / "s", 1) + " distill.effort_loss=-1", &out), 2);
  EXPECT_TRUE(contains(out, "distill.effort_loss")) << out;
  EXPECT_EQ(run_cli(distill_args(d / "s", 1) + " distill.region_scale_max=0.5", &out), 2);
  EXPECT_TRUE(contains(out, "distill.region_scale_max")) << out;
  // Its student samples with no term at sampling time.
  ASSERT_EQ(
      run_cli("sample --run " + (d / "steered") +
                  " --prompt 'a person walks' --region left_upper=1.3 --frames 24 --threads 1 --out " + (d / "m.npy"),
              &out),
      0)
      << out;
  EXPECT_EQ(run_cli(distill_args(d / "s", 1) + " --teacher-effort-term 2", &out), 2);
  EXPECT_TRUE(contains(out, "distill.teacher_effort_term")) << out;
  EXPECT_EQ(run_cli(distill_args(d / "s", 1) + " --teacher-effort-term nan", &out), 2);
  EXPECT_TRUE(contains(out, "distill.teacher_effort_term")) << out;
}

TEST(Distill, AStudentEditsTransfersAndIsScoredLikeAnyRun) {
  test::TempDir d;
  std::string out;
  const std::string student = d / "student";
  ASSERT_EQ(run_cli(distill_args(student, 3), &out), 0) << out;
  ASSERT_EQ(run_cli("sample --run " + student +
                        " --prompt 'a person walks forward' --frames 48 --seed 1 --threads 1"
                        " --out " +
                        (d / "m.npy") + " --features " + (d / "f.npy"),
                    &out),
            0)
      << out;
  ASSERT_EQ(run_cli("edit --run " + student + " --motion " + (d / "f.npy") +
                        " --prompt 'a person walks forward' --region left_upper=1.3 --steps 2 --threads 1 --out " +
                        (d / "e.npy"),
                    &out),
            0)
      << out;
  EXPECT_TRUE(fs::exists(d / "e.npy"));
  ASSERT_EQ(run_cli("transfer --run " + student + " --from " + (d / "f.npy") +
                        " --prompt 'a person kicks' --steps 2 --threads 1 --out " + (d / "t.npy"),
                    &out),
            0)
      << out;
  EXPECT_TRUE(fs::exists(d / "t.npy"));
  // A protocol's default of 50 steps is taken down to the student's 4.
  ASSERT_EQ(
      run_cli("eval consistency --run " + student + " --seeds 1 --frames 48 --threads 1 --no-plots --out " +
                  (d / "eval") + " --prompts " + std::string(EFFORT_SOURCE_DIR) + "/experiments/eval/prompts.yaml",
              &out),
      0)
      << out;
  EXPECT_TRUE(contains(out, "frames, consistency 4, guidance")) << out;
}

TEST(Distill, ASweepPointAddsTheDistillStage) {
  // A point with distill.after_training trains its teacher, then its student in POINT/student;
  // it is finished only once both are, and the sweep reports the stage.
  test::TempDir d;
  test::write_text(
      d / "sweep.yaml",
      "base: " + std::string(EFFORT_SOURCE_DIR) +
          "/experiments/quickstart.yaml\nname: tiny\ndata: {root: " + test::prepared_sample_data() +
          "}\ndenoiser: {dim: 32}\ntext: {dim: 16}\n"
          "train:\n  crop_frames: 48\n  vae: {steps: 4, batch_size: 4}\n  denoiser: {steps: 4, batch_size: "
          "4}\n  distill: {steps: 3, batch_size: 4}\n"
          "sweep:\n  mode: list\n  runs:\n    - {name: teacher, set: {seed: 1}}\n"
          "    - {name: with_student, set: {distill.after_training: true, distill.skip: 50}}\n");
  std::string out;
  ASSERT_EQ(run_cli("sweep " + (d / "sweep.yaml") + " --run-dir " + (d / "runs"), &out), 0) << out;
  EXPECT_FALSE(fs::exists(d / "runs/teacher/student"));
  const std::string student = d / "runs/with_student/student";
  EXPECT_TRUE(fs::exists(student + "/finished.json")) << out;
  EXPECT_TRUE(fs::exists(d / "runs/with_student/finished.json")) << out;
  EXPECT_TRUE(contains(read_file(student + "/config.yaml"), "skip: 50")) << read_file(student + "/config.yaml");
  EXPECT_TRUE(contains(read_file(student + "/teacher.yaml"), "runs/with_student"))
      << read_file(student + "/teacher.yaml");
  const std::string record = read_file(d / "runs/sweep.json");
  EXPECT_TRUE(contains(record, "\"stage\":\"distill\"")) << record;
  ASSERT_EQ(run_cli("sample --run " + student + " --prompt 'a person walks' --steps 2 --frames 24 --threads 1 --out " +
                        (d / "m.npy"),
                    &out),
            0)
      << out;
  // The stage alone, resumed on the finished student, and refused where the run has none.
  EXPECT_EQ(run_cli("train " + (d / "runs/with_student/point.yaml") + " --run-dir " + (d / "runs/with_student") +
                        " --stage distill --threads 1",
                    &out),
            0)
      << out;
  EXPECT_EQ(run_cli("train " + (d / "runs/teacher/point.yaml") + " --run-dir " + (d / "runs/teacher") +
                        " --stage distill --threads 1",
                    &out),
            2)
      << out;
  EXPECT_TRUE(contains(out, "distill.after_training")) << out;
}

TEST(Distill, BadInputsAreClearErrors) {
  test::TempDir d;
  std::string out;
  EXPECT_EQ(run_cli("distill --run " + (d / "nothing") + " --run-dir " + (d / "s"), &out), 1);
  EXPECT_TRUE(contains(out, "not a trained run folder")) << out;
  // The student keeps its teacher's model.
  EXPECT_EQ(run_cli(distill_args(d / "s", 2, " denoiser.dim=64"), &out), 1);
  EXPECT_TRUE(contains(out, "a distillation may set distill.*")) << out;
  EXPECT_EQ(run_cli(distill_args(d / "s", 2, " distill.guidance_min=9 distill.guidance_max=3"), &out), 2);
  EXPECT_TRUE(contains(out, "distill.guidance_min")) << out;
  EXPECT_EQ(run_cli(distill_args(d / "s", 2, " distill.skip=0"), &out), 2);
  EXPECT_TRUE(contains(out, "distill.skip")) << out;
  EXPECT_EQ(run_cli(distill_args(d / "s", 2, " distill.loss=l3"), &out), 2);
  EXPECT_EQ(run_cli(distill_args(d / "s", 2, " distill.skip=100 distill.max_steps=16"), &out), 2);
  EXPECT_TRUE(contains(out, "distill.max_steps: 16 is more than the 10 points")) << out;
  EXPECT_EQ(run_cli("distill --run " + teacher() + " --run-dir " + teacher() + " train.distill.steps=1", &out), 1);
  EXPECT_TRUE(contains(out, "is the teacher's own folder")) << out;
  // A student is not distilled again; its default requests take no effort guidance.
  ASSERT_EQ(run_cli(distill_args(d / "student", 2, " sampling.effort_guidance=1"), &out), 0) << out;
  EXPECT_EQ(run_cli("sample --run " + (d / "student") + " --prompt 'a person walks' --frames 24 --threads 1 --out " +
                        (d / "m.npy"),
                    &out),
            0)
      << out;
  EXPECT_EQ(run_cli("distill --run " + (d / "student") + " --run-dir " + (d / "s2"), &out), 1);
  EXPECT_TRUE(contains(out, "is itself a distilled student")) << out;
}

}  // namespace
}  // namespace effort
