# #32: models/configs/general-stage3-layouts.yaml with the paper's layouts in three quarters of the episodes (a
# quarter each, 150 s), drawn networks in the rest: the second candidate of the third stage, resumed from
# stage 2 (models/general.zip as of a37d9a2).
ent_coef: 0.005
scenario_params:
  layouts: {single: 0.25, consecutive: 0.25, split: 0.25}
