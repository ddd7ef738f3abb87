# The paper's configuration (Table S1): D = 256, 8 heads, 5 layers, batch 64, lr 5e-4 with a x0.1
# decay at 50k iterations, DDIM 50 steps, guidance 7.5. Training it is days of GPU time; on the
# prepared Bandai data one epoch is about 10,600 motions / 64 = 166 steps, so 500 epochs = 83k steps.
base: data.yaml
name: paper
seed: 1
vae: {type: skeleton_vae, channels: 32, latent: 32, kl_weight: 0.02}
text: {type: learned, dim: 512, layers: 4, heads: 8}
conditioning: {type: ema, metrics: [peak, collective], attn_dropout: 0.1}
denoiser: {dim: 256, heads: 8, layers: 5, dropout: 0.1}
diffusion: {steps: 1000, beta_start: 0.00085, beta_end: 0.012, schedule: scaled_linear}
train:
  caption_dropout: 0.1
  vae: {steps: 50000, batch_size: 64, lr: 2.0e-4, warmup: 2000, checkpoint_every: 2000, val_every: 1000}
  denoiser: {steps: 83000, batch_size: 64, lr: 5.0e-4, beta1: 0.9, beta2: 0.99, weight_decay: 1.0e-6, warmup: 2000,
             decay_at: [50000], decay_factor: 0.1, checkpoint_every: 2000, val_every: 1000}
# effort_term (ours, issue 12): the differentiable effort term steers the regions a request names
# to their targets and holds the others; 0 gives the paper's sampler exactly.
sampling: {steps: 50, guidance: 7.5, effort_term: 1}
