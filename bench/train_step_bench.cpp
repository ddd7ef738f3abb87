// Training step time of the C++ VAE and denoiser at the experiment's sizes (forward + backward +
// AdamW), for a given batch and window length. Prints seconds per step and samples/s.
#include <torch/torch.h>

#include <chrono>
#include <cstdio>

#include "framework/core/config.h"
#include "framework/core/schema.h"
#include "framework/model/effort_model.h"

using namespace effort;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: train_step_bench EXP.yaml [batch] [frames] [threads] [steps]\n");
    return 2;
  }
  Config cfg = Config::load(argv[1]);
  validate_experiment(cfg);
  int batch = argc > 2 ? std::atoi(argv[2]) : 32, frames = argc > 3 ? std::atoi(argv[3]) : 196;
  int threads = argc > 4 ? std::atoi(argv[4]) : 2, steps = argc > 5 ? std::atoi(argv[5]) : 5;
  torch::set_num_threads(threads);
  auto vae = build_vae(cfg);
  EffortModel model(cfg, *vae);
  model->text().fit({"a person walks forward", "a person waves their left hand"});
  auto x = torch::randn({batch, frames, 263});
  auto mask = torch::ones({batch, frames}, torch::kBool);
  torch::optim::AdamW vopt(vae->parameters(), torch::optim::AdamWOptions(1e-3));
  torch::optim::AdamW dopt(model->parameters(), torch::optim::AdamWOptions(1e-3));
  std::vector<std::string> caps(batch, "a person walks forward");
  auto z = torch::randn({batch, frames / 4, 7, vae->latent_channels()});
  auto effort = torch::ones({batch, 7, 2});
  auto pad = torch::zeros({batch, frames / 4}, torch::kBool);
  auto t = torch::randint(0, 1000, {batch}, torch::kLong);
  auto time_it = [&](const char* name, auto&& fn) {
    fn();
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < steps; ++i) fn();
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / steps;
    std::printf("%-10s batch %d frames %d threads %d: %.3f s/step, %.1f samples/s\n", name, batch, frames, threads, s, batch / s);
  };
  time_it("vae", [&] {
    vopt.zero_grad();
    vae->loss(x, mask).backward();
    vopt.step();
  });
  time_it("denoiser", [&] {
    dopt.zero_grad();
    model(z, t, caps, effort, pad).pow(2).mean().backward();
    dopt.step();
  });
  std::printf("openblas core type: %s\n", std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "(auto)");
  return 0;
}
