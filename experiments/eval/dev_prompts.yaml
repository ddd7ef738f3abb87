# The development prompts: the set on which settings (effort-term weights, softness, guidance
# weights, ceilings) are chosen, so that prompts.yaml and selectivity_test.yaml stay for reporting.
# The same kinds of action as prompts.yaml, phrased apart from it and from every training caption.
lower_body: [someone runs backwards, someone dashes to the right, someone kicks to the left, someone runs and turns right]
upper_body: [someone waves with both hands, someone waves with their left hand, someone waves with their right hand,
             someone punches with their left hand, someone raises their hands, someone slashes forward]
full_body: [someone briefly dances, someone briefly bows]
