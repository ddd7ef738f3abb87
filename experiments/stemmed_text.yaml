# The learned text encoder reading word stems (Snowball: punch, punches and punching are one
# token) against the quality table's EMA recipe (ablations.yaml's ema_peak_coll point) over the
# same 3 training seeds: the same VAE per seed (stage 1 reads no text); only the words differ.
# Compared on the held-out prompt files (docs/results: stemmed words).
base: small.yaml
name: stemmed_text
sampling: {effort_term: 0}
text: {stem: true}
sweep:
  seeds: [1, 2, 3]
