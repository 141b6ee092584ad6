# general-stage3-layouts.yaml with 25 % of the episodes each.
base: general-stage3-layouts.yaml
scenario_params:
  layouts: {single: 0.25, consecutive: 0.25, split: 0.25}
