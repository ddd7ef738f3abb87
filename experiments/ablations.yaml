# Data ablations that exist today; the model ablations of the paper (peak-only, coll-only, global
# embedding, adverb baseline) join this sweep when their plugins land.
base: data.yaml
name: ablations
sweep:
  mode: list
  runs:
    - {name: augmented, set: {data.augmented: true}}
    - {name: no_augmentation, set: {data.augmented: false}}
