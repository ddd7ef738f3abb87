# Quick start: a tiny model that trains in a few minutes on 2 cores, to see the whole pipeline
# (prepare -> VAE -> denoiser -> sample) work. Its motions are rough; see small.yaml for a model
# worth sampling from.
base: data.yaml
name: quickstart
seed: 1
# The VAE's convolutions see a motion's edge frames repeated beyond its ends, and an L1 term on
# the joints' frame-to-frame change: a reconstruction's per-region effort then stays near the
# input's (docs/results/2026-12-24-vae-effort-error.md).
vae: {type: skeleton_vae, channels: 32, latent: 32, temporal_padding: replicate, displacement_weight: 2}
text: {type: learned, dim: 64, layers: 1, heads: 2}
conditioning: {type: ema, metrics: [peak, collective]}
denoiser: {dim: 64, heads: 4, layers: 3, dropout: 0.1}
train:
  crop_frames: 120
  vae: {steps: 300, batch_size: 16, lr: 2.0e-3, warmup: 20, checkpoint_every: 150, val_every: 150, log_every: 25}
  denoiser: {steps: 400, batch_size: 16, lr: 1.0e-3, warmup: 20, checkpoint_every: 200, val_every: 200, log_every: 25}
sampling: {steps: 20, guidance: 2.5}
