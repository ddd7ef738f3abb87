# The text-motion evaluator of `effort eval standard` (FID, R-precision, MM-Dist, Diversity,
# MultiModality): T2M's conv + GRU encoders with TMR's InfoNCE loss (plugins/evaluator), trained
# on the training split's original clips only, validated on the val split's. Minutes on 2 cores:
#   effort train-evaluator experiments/evaluator.yaml --run-dir runs/evaluator
base: data.yaml
name: evaluator
seed: 1
data: {augmented: false}
# embed 64: FID fits a 64 x 64 covariance to the 132 real test clips of the prepared Bandai data.
evaluator: {type: contrastive_gru, hidden: 256, word_dim: 128, embed: 64, temperature: 0.1, dropout: 0.1}
train:
  evaluator: {steps: 2000, batch_size: 64, lr: 1.0e-3, warmup: 100, decay_at: [1600], checkpoint_every: 250, val_every: 250, log_every: 50}
