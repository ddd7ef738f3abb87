# The prepared Bandai Namco data (`effort data prepare --out data/bandai`), shared by experiments.
data:
  type: humanml3d
  root: data/bandai
  split: train
  min_frames: 40
  max_frames: 196
  augmented: true
