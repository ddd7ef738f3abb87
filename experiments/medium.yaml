# The larger configuration of the anatomical-control work: the paper's denoiser width and heads (D = 256, 8 heads) at
# 4 layers, a wider text encoder, on small.yaml's VAE, batch and schedule. Its denoiser stage
# took 2 h 03 min here at 1 thread beside other jobs (0.4 steps/s); small.yaml's VAE is the same,
# so a run can reuse one (copy its vae/ folder into the run, then --stage denoiser).
base: small.yaml
name: medium
text: {type: learned, dim: 256, layers: 3, heads: 8}
denoiser: {dim: 256, heads: 8, layers: 4, dropout: 0.1}
train:
  denoiser: {steps: 3000, batch_size: 16, lr: 7.0e-4, warmup: 200, decay_at: [2600], checkpoint_every: 250, val_every: 250, log_every: 50}
