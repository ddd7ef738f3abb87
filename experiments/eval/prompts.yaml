# The metric-to-motion consistency prompts, for reporting: a Bandai Namco analogue of the paper's
# Table II (lower, upper and full body actions that the Bandai contents cover). Each is a new
# combination of the words the training captions use: no training caption, containing none and
# part of none (tests/unit/heldout_prompts_test.cpp checks every file of this folder against the
# captions `effort data prepare` writes). Settings are chosen on dev_prompts.yaml, never on these.
lower_body: [a person runs backwards, a person dashes to the left, a person kicks to the right,
             a person runs and turns left]
upper_body: [a person waves with both hands, a person waves with their left hand, a person waves with their right hand,
             a person punches with their right hand, a person raises their hands, a person slashes forward]
full_body: [a person briefly dances, a person briefly bows]
