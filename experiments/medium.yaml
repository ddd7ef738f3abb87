# The larger configuration of issue 12: the paper's denoiser width and heads (D = 256, 8 heads) at
# 4 layers, a wider text encoder, on small.yaml's VAE, batch and schedule: 4x small.yaml's
# denoiser parameters. It trains here in about 1.5 hours at 1 thread (denoiser only: reuse small.yaml's VAE, it is the same).
base: small.yaml
name: medium
text: {type: learned, dim: 256, layers: 3, heads: 8}
denoiser: {dim: 256, heads: 8, layers: 4, dropout: 0.1}
train:
  denoiser: {steps: 3000, batch_size: 16, lr: 7.0e-4, warmup: 200, decay_at: [2600], checkpoint_every: 250, val_every: 250, log_every: 50}
