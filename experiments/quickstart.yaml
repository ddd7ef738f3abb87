# Quick start: a few minutes on 2 cores. Until the model issue lands, the quick start prepares the
# dataset and prints its effort table; this file names the data every later stage reads.
base: data.yaml
name: quickstart
seed: 1
