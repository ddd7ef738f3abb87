# Anatomical control: candidates for "one region's effort moves that region, and only
# that region", each a point of one sweep over small.yaml, judged by `effort eval selectivity`
# (target rho, leakage, gain) beside consistency, effort-mae and the validation loss.
#   reference        small.yaml's model (EMA over every region token) with the model's own
#                    sampler: every point but effort_term samples with sampling.effort_term 0
#   effort_term      the reference with small.yaml's default sampler, the differentiable effort
#                    term (the metrics a request names steered to their targets, the others
#                    held at the same request without them): the one that met the goals
#   own_region       latent group g reads only effort region g's token (conditioning.scope)
#   longer           the same model trained twice as long: the "just train more" control
#   warp             data whose regions vary independently: region-warped copies (W1_/W2_), one
#                    region replaying its own motion x1.3..x2 faster or slower than the rest, from
#                    `effort data prepare --out data/bandai-warp --warp-copies 2`
#   warp_own_region  both, sampled with effort guidance w_e = 3 (the best of the anatomical-control runs: target
#                    rho 0.85, gain x1.81 of the asked x1.86, the regions not riding on the target
#                    changing by 6 %; see docs/results/2026-12-15-selectivity.md)
#   warp_own_region_dropout  the same with region-token dropout: each region's metric token is
#                    replaced by a learned "unspecified" token with chance 0.1 in training
#   token_dropout    region-token dropout alone, on small.yaml
# Sampling-time candidates need no point: `effort eval selectivity --effort-guidance W` or
# `--effort-term W` (the differentiable effort term) on any run.
base: small.yaml
name: anatomical
sampling: {effort_term: 0}
sweep:
  mode: list
  runs:
    - {name: reference, set: {}}
    - {name: effort_term, set: {sampling.effort_term: 1}}
    - {name: own_region, set: {conditioning.scope: own_region}}
    - {name: longer, set: {train.denoiser.steps: 6000, train.denoiser.decay_at: [5200]}}
    - {name: warp, set: {data.root: data/bandai-warp}}
    - {name: warp_own_region, set: {data.root: data/bandai-warp, conditioning.scope: own_region, sampling.effort_guidance: 3}}
    - {name: warp_own_region_dropout, set: {data.root: data/bandai-warp, conditioning.scope: own_region, conditioning.token_dropout: 0.1, sampling.effort_guidance: 3}}
    - {name: token_dropout, set: {conditioning.token_dropout: 0.1}}
