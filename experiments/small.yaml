# A model that reaches useful samples in under 30 minutes on 2 cores (full prepared Bandai data):
# training windows are random 120-frame crops, batches of 16.
base: data.yaml
name: small
seed: 1
# The VAE's convolutions see a motion's edge frames repeated beyond its ends, and an L1 term on
# the joints' frame-to-frame change: a reconstruction's per-region effort then stays near the
# input's (docs/results/2026-12-24-vae-effort-error.md).
vae: {type: skeleton_vae, channels: 32, latent: 32, temporal_padding: replicate, displacement_weight: 2}
# Stemmed words: punch, punches and punching are one token (docs/sampling.md).
text: {type: learned, dim: 128, layers: 2, heads: 4, stem: true}
conditioning: {type: ema, metrics: [peak, collective]}
denoiser: {dim: 128, heads: 4, layers: 3, dropout: 0.1}
train:
  crop_frames: 120
  vae: {steps: 1500, batch_size: 16, lr: 2.0e-3, warmup: 100, decay_at: [1200], checkpoint_every: 500, val_every: 250, log_every: 50}
  denoiser: {steps: 3000, batch_size: 16, lr: 1.0e-3, warmup: 100, decay_at: [2600], checkpoint_every: 250, val_every: 250, log_every: 50}
# effort_term: the differentiable effort term (docs/sampling.md), on for requests that name regions.
sampling: {steps: 50, guidance: 2.5, effort_term: 1}
