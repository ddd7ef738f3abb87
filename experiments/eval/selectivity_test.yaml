# The selectivity prompts, for reporting: walking, waving and punching, as new combinations of the
# training captions' words (no training caption, containing none and part of none: checked by
# tests/unit/heldout_prompts_test.cpp). 3 prompts x 7 targets x 7 scales = 147 motions a seed.
# Settings are chosen on selectivity_dev.yaml.
lower_body: [a person walks briefly]
upper_body: [a person waves with both hands, a person punches with their right hand]
