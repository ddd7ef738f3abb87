# Held-out paraphrases of the three actions of issue 12's measurements (walking, waving, punching):
# no caption of the prepared Bandai data contains any of them, which
# tests/unit/heldout_prompts_test.cpp checks against the captions `effort data prepare` writes for
# every clip of the archives. Their verbs are words the captions use; the rest is new phrasing
# ("straight ahead", "with both hands"). 3 prompts x 7 targets x 7 scales = 147 motions a seed.
lower_body: [a person walks straight ahead]
upper_body: [a person waves with both hands, a person punches straight ahead]
