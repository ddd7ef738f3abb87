#include "tests/grpc/tiny_run.h"

#include <gtest/gtest.h>

#include "tests/test_support.h"

namespace effort::test {

const std::string& tiny_served_run() {
  static TempDir* dir = nullptr;
  static std::string run;
  if (!dir) {
    dir = new TempDir();
    std::string out;
    run = *dir / "run";
    std::string tiny = " data.root=" + prepared_sample_data() +
                       " denoiser.dim=32 text.dim=16 train.vae.steps=6 train.denoiser.steps=6 train.vae.batch_size=4"
                       " train.denoiser.batch_size=4 train.crop_frames=48 train.threads=1";
    if (run_cli("train " + std::string(EFFORT_SOURCE_DIR) + "/experiments/quickstart.yaml" + tiny + " --run-dir " + run,
                &out) != 0)
      ADD_FAILURE() << out;
  }
  return run;
}

}  // namespace effort::test
