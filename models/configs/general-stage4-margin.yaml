# #32: a last stage of models/general.zip (125 min on its clock), resumed for at most the 55 minutes its 3 hours
# leave: the stage-3 layouts and entropy bonus (general-stage3-layouts.yaml) with the separation penalty starting 150 m
# outside the minimum (env.reward.separation_margin_m, as in general-layouts-margin.yaml), because the shipped
# generalist's I at 10 on the held-out 3-feeder merge (18.6 %) is the one cell of #32's bar it misses. Run with
# `--timesteps 29000000`: the resumed run's learning rate (lin_3e-4, not a staged key) then anneals from about
# 1e-4 to 0 over the stage, so that the policy moves less than the 55-minute stage at --timesteps 40000000 did
# (it lowered that I to 6.3 % but lost a validation cell; docs/results.md, 2026-12-18 06:29 UTC). Run on 2026-12-18
# (docs/results.md, 09:28 UTC): merge-3's I at 10 4.9 %, but 35/45 on validation against the shipped 38; not shipped.
base: general-stage3-layouts.yaml
env:
  reward: {separation_margin_m: 150.0}
