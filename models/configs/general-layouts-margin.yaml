# #32: models/configs/general-layouts.yaml (the recipe of models/general.zip) with the separation penalty starting
# 150 m outside the minimum (env.reward.separation_margin_m, as the specialists' separation stages had it), so that
# aircraft feel their neighbours before an intrusion. Written because the shipped generalist's I at 10 on the
# held-out 3-feeder merge (18.6 %) is the one cell of #32's bar it misses, and a longer run that lowered it (to
# 6.3 %) lost a paper cell on validation (37/45 against 38; docs/results.md, 2026-12-18 06:29 UTC).
# Run on 2026-12-18 for 80 minutes (docs/results.md, 06:29 UTC): 27/45 on validation, merge-3's I at 10 5.3 %; not
# shipped (its 18-minute resumed stage was lost with its machine).
base: general-layouts.yaml
env:
  reward: {separation_margin_m: 150.0}
