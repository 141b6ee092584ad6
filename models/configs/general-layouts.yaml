# general-separate.yaml with an entropy bonus and the paper's three layouts mixed in from the start (15 % each).
base: general-separate.yaml
ent_coef: 0.005
scenario_params:
  layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
