# #32/#31: models/configs/general.yaml (the generalist's recipe: random networks, mixed fleets of 3, 5 and 10,
# target_kl 0.02) with the value function on a features extractor of its own (critic: separate; see
# models/configs/ws-local-gap-authors-separate.yaml for why).
base: general.yaml
policy_kwargs:
  critic: separate
