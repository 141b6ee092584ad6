# A resumed stage of the generalist: the paper's three layouts mixed in (15 % each) under an entropy bonus.
base: general-stage2-ent.yaml
scenario_params:
  layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
