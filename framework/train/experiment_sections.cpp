// The `train:` section of an experiment (`diffusion:` is declared by framework/diffusion, `sampling:` by
// framework/sampling).
#include "framework/core/schema.h"
#include "framework/train/trainer.h"

namespace effort {
namespace {

Field train_section() {
  Schema s;
  s.map("vae", train_stage_schema(2000, 1e-3), "stage 1: the VAE");
  s.map("denoiser", train_stage_schema(4000, 5e-4), "stage 2: the text encoder and denoiser");
  s.map("evaluator", train_stage_schema(3000, 1e-3), "the text-motion evaluator (`effort train-evaluator`)");
  // 250 steps: longer distillations drift from the teacher (jerkier, a larger effort error).
  s.map("distill", train_stage_schema(250, 2e-4), "a few-step student distilled from a trained run (`effort distill`)");
  s.number("caption_dropout", 0.1, 0, 1, "fraction of captions dropped to \"\" (classifier-free guidance)");
  s.integer("threads", 0, 0, 256, "intra-op threads (0 = all cores)");
  s.integer("crop_frames", 196, 8, 10000, "training windows are random crops of at most this many frames");
  Field f{"train", FieldType::kMap, "training of both stages"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

}  // namespace
EFFORT_EXPERIMENT_SECTION(train_section());
}  // namespace effort
