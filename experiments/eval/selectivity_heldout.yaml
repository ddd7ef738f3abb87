# The three held-out prompts of issue 12's measurements (walking, waving, punching): a quick
# selectivity check (3 prompts x 7 targets x 7 scales = 147 motions a seed).
lower_body: [a person walks forward]
upper_body: [a person waves both hands, a person punches]
