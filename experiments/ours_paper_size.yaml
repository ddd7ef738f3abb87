# The project's own recipe at the paper's size: paper.yaml's architecture, data and schedule with
# the two departures this project recommends (docs/design.md, "Departures from the paper"):
# - a text encoder learned with the denoiser instead of the frozen CLIP tower (no CLIP weights
#   ship here, and Bandai's captions are a small closed vocabulary);
# - the differentiable effort term at sampling time (sampling.effort_term: 1), which steers the
#   regions a request names and holds the others. It is a sampling-time optimiser: its control
#   is the optimiser's, and docs/results shows what it costs.
# - the held-still copies of the prepared data (data.still), as small.yaml trains with;
# - the VAE's temporal convolutions with the edge frames repeated and an L1 term on the joints'
#   frame-to-frame change (vae.temporal_padding, vae.displacement_weight), as small.yaml's.
# small.yaml is the same recipe at a size that trains in under 30 minutes on 2 cores.
base: paper.yaml
name: ours_paper_size
data: {still: true}
vae: {temporal_padding: replicate, displacement_weight: 2}
text: {type: learned, dim: 512, layers: 4, heads: 8}
sampling: {effort_term: 1}
