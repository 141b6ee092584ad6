# general-stage3-layouts.yaml with the separation penalty reaching 150 m outside the minimum.
base: general-stage3-layouts.yaml
env:
  reward: {separation_margin_m: 150.0}
