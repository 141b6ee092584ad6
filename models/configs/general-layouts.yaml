# #32: a fresh generalist with the paper's three layouts in its distribution from the start: the recipe of
# models/configs/general-separate.yaml (the sequencer cloned on random networks, DAgger, PPO with the decaying
# imitation term, the gap terms, the separate critic, mixed fleets of 3, 5 and 10, target_kl 0.02), the entropy
# bonus of stage 2 (general-stage2-ent.yaml) and the layouts of stage 3 (general-stage3-layouts.yaml: 15 % of the
# episodes each, flown for the paper's 150 s). The generalist shipped before 4313cd9 reached these in three
# resumed stages; this recipe made models/general.zip since 4313cd9.
base: general-separate.yaml
ent_coef: 0.005
scenario_params:
  layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
