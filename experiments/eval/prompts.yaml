# The metric-to-motion consistency prompts: a Bandai Namco analogue of the paper's Table II
# (lower, upper and full body actions that the Bandai contents cover).
lower_body: [a person walks forward, a person runs forward, a person dashes, a person kicks]
upper_body: [a person waves both hands, a person waves the left hand, a person waves the right hand, a person punches,
             a person raises both hands, a person slashes]
full_body: [a person dances, a person bows]
