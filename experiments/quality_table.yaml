# The quality table's comparison over training seeds: every point of the paper's ablations
# (ablations.yaml: EMA with both metrics, peak only, collective only, the global embedding, no
# speed augmentation, the adverb baseline) trained with 3 seeds, so that each claim between two
# recipes rests on a Welch test over training seeds (`effort eval standard --runs`, then
# `effort eval report --compare`). 18 points of small.yaml's recipe.
base: ablations.yaml
name: quality_table
sweep:
  seeds: [1, 2, 3]
