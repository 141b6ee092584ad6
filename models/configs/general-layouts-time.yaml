# #32: models/configs/general-layouts.yaml with a cost of 0.05 per step for every aircraft still flying
# (env.reward.time). The generalist shipped at 32e4e95 missed every T cell of Table 1 (consecutive at 3: 103.5 s against the
# specialist's 87.9 and the paper's 96.8): nothing in the paper's reward presses for time but the discount.
# 0.05 is a third of the progress term's reward for a step at v_min (5 per km, 31 m).
base: general-layouts.yaml
env:
  reward: {time: 0.05}
