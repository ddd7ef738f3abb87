// The `train:`, `diffusion:` and `sampling:` sections of an experiment.
#include "framework/core/schema.h"
#include "framework/train/trainer.h"

namespace effort {
namespace {

Field train_section() {
  Schema s;
  s.map("vae", train_stage_schema(2000, 1e-3), "stage 1: the VAE");
  s.map("denoiser", train_stage_schema(4000, 5e-4), "stage 2: the text encoder and denoiser");
  s.map("evaluator", train_stage_schema(3000, 1e-3), "the text-motion evaluator (`effort train-evaluator`)");
  s.number("caption_dropout", 0.1, 0, 1, "fraction of captions dropped to \"\" (classifier-free guidance)");
  s.integer("threads", 0, 0, 256, "intra-op threads (0 = all cores)");
  s.integer("crop_frames", 196, 8, 10000, "training windows are random crops of at most this many frames");
  Field f{"train", FieldType::kMap, "training of both stages"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

Field diffusion_section() {
  Schema s;
  s.integer("steps", 1000, 2, 100000, "diffusion steps")
      .number("beta_start", 0.00085, 1e-8, 0.5, "first beta")
      .number("beta_end", 0.012, 1e-8, 0.999, "last beta")
      .string("schedule", "scaled_linear", "beta schedule", {"scaled_linear", "linear"});
  Field f{"diffusion", FieldType::kMap, "the noise schedule (v-prediction)"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

Field sampling_section() {
  Schema s;
  s.integer("steps", 50, 1, 1000, "DDIM steps")
      .number("guidance", 7.5, 0, 100, "classifier-free guidance weight w")
      .number("effort_guidance", 0, 0, 20, "effort guidance weight w_e (0: the paper's Eq. 12)")
      .number("effort_term", 0, 0, 1,
              "differentiable effort term: the fraction of the effort error removed per DDIM step (0: off)")
      .number("effort_term_from", 0, 0, 1,
              "the fraction of DDIM steps sampled before the effort term starts (0: from the first; the last step "
              "always has it)")
      .number("effort_term_peak_softness", 0.05, 0, 1,
              "the effort term's gradient of a peak spread over the frames within about this fraction of it "
              "(softmax at temperature softness x peak; 0: the largest frame's alone, the default before 2026-12-18); "
              "the value steered is the true peak either way")
      .number("edit_skate_ceiling", 1, 0, 100,
              "under the effort term, an edit's foot skating is pulled under this multiple of its input's VAE "
              "reconstruction's (0: no bound; edits only, generation has no reference to bound it by)");
  Field f{"sampling", FieldType::kMap, "defaults of `effort sample`"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

}  // namespace
EFFORT_EXPERIMENT_SECTION(train_section());
EFFORT_EXPERIMENT_SECTION(diffusion_section());
EFFORT_EXPERIMENT_SECTION(sampling_section());
}  // namespace effort
