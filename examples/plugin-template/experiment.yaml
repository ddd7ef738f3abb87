# The template's plugins in a model: the quick start's tiny recipe with the gated global
# conditioning and the gated feed-forward in every denoiser block. The library path is relative
# to this file; give the prepared data on the command line:
#   effort train experiment.yaml data.root=DATA --run-dir runs/template
plugins: [build/libeffort_template.so]
name: template
seed: 1
data: {type: humanml3d, root: data/bandai, split: train, min_frames: 40, max_frames: 196, augmented: true}
vae: {type: skeleton_vae, channels: 32, latent: 32, temporal_padding: replicate, displacement_weight: 2}
text: {type: learned, dim: 64, layers: 1, heads: 2}
conditioning: {type: gated_global, gate_init: 0}
denoiser:
  dim: 64
  heads: 4
  layers: 3
  dropout: 0.1
  block: [temporal_attention, skeletal_attention, metric_attention, text_cross_attention, gated_feed_forward]
train:
  crop_frames: 120
  vae: {steps: 300, batch_size: 16, lr: 2.0e-3, warmup: 20, checkpoint_every: 150, val_every: 150, log_every: 25}
  denoiser: {steps: 400, batch_size: 16, lr: 1.0e-3, warmup: 20, checkpoint_every: 200, val_every: 200, log_every: 25}
sampling: {steps: 20, guidance: 2.5}
