# The paper's ablations (Table III, S2) as one sweep over small.yaml: EMA with peak+collective,
# peak only, collective only, the global embedding, no speed augmentation, and the adverb baseline.
base: small.yaml
name: ablations
# The paper's sampler for its ablations: the differentiable effort term (small.yaml's default)
# would steer every conditioning module toward the requested effort alike.
sampling: {effort_term: 0}
# The quality table's recipes were trained and measured with unstemmed words (stemmed_text.yaml
# is small.yaml's recipe, stemmed, over the same seeds).
text: {stem: false}
sweep:
  mode: list
  runs:
    - {name: ema_peak_coll, set: {conditioning.type: ema, conditioning.metrics: [peak, collective]}}
    - {name: ema_peak_only, set: {conditioning.type: ema, conditioning.metrics: [peak]}}
    - {name: ema_coll_only, set: {conditioning.type: ema, conditioning.metrics: [collective]}}
    - {name: global_embedding, set: {conditioning.type: global_embedding}}
    - {name: no_augmentation, set: {data.augmented: false}}
    - {name: adverb_baseline, set: {conditioning: {type: adverb_text}}}
