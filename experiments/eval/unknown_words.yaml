# Prompts with words no training caption uses (a learned text encoder maps them to <unk>):
# reported apart from the in-vocabulary sets, to show what the model makes of words it cannot
# read. Each holds at least one unknown word (checked by tests/unit/heldout_prompts_test.cpp).
lower_body: [a person walks straight ahead, a man jogs happily across the room]
upper_body: [a person waves with both arms, a person punches straight ahead, a person throws a ball]
full_body: [a person jumps, a person squats]
