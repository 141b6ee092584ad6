# A resumed stage: the separation terms (penalty weight 2, reaching 150 m outside the minimum; conflict 2).
env:
  reward: {separation: 2.0, separation_margin_m: 150.0, conflict: 2.0}
