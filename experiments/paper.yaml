# The paper as written (Table S1 and Sections III-D, IV-A): D = 256, 8 heads, 5 layers, the frozen
# CLIP ViT-B/32 text tower, batch 64, AdamW lr 5e-4 with a x0.1 decay at 50k iterations, DDIM 50
# steps, guidance 7.5, and the paper's own sampler (no effort term). Training it is days of GPU
# time; on the prepared Bandai data one epoch is about 10,600 motions / 64 = 166 steps, so 500
# epochs = 83k steps.
# CLIP's weights are not shipped: convert OpenAI's ViT-B-32.pt once (docs/design.md, "The paper's setup")
# into models/clip_text.pt, or point text.weights at the file:
#   effort train experiments/paper.yaml text.weights=/path/clip_text.pt --run-dir runs/paper
# The project's own recipe at this size is experiments/ours_paper_size.yaml.
base: data.yaml
name: paper
seed: 1
# The paper's augmentation is speed variants alone: the held-still and region-warped copies that
# `effort data prepare` can add are this project's (docs/design.md, "Departures from the paper").
data: {still: false, warped: false}
vae: {type: skeleton_vae, channels: 32, latent: 32, kl_weight: 0.02}
text: {type: clip, weights: models/clip_text.pt}
conditioning: {type: ema, metrics: [peak, collective], attn_dropout: 0.1}
denoiser: {dim: 256, heads: 8, layers: 5, dropout: 0.1}
diffusion: {steps: 1000, beta_start: 0.00085, beta_end: 0.012, schedule: scaled_linear}
train:
  caption_dropout: 0.1
  vae: {steps: 50000, batch_size: 64, lr: 2.0e-4, warmup: 2000, checkpoint_every: 2000, val_every: 1000}
  denoiser: {steps: 83000, batch_size: 64, lr: 5.0e-4, beta1: 0.9, beta2: 0.99, weight_decay: 1.0e-6, warmup: 2000,
             decay_at: [50000], decay_factor: 0.1, checkpoint_every: 2000, val_every: 1000}
sampling: {steps: 50, guidance: 7.5, effort_term: 0}
