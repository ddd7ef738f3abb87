# The selectivity prompts on which settings are chosen (dev); selectivity_test.yaml reports.
lower_body: [someone walks briefly]
upper_body: [someone waves with both hands, someone punches with their left hand]
