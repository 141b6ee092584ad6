# #32: a third stage of the generalist, resumed (--resume) from stage 2 (models/general.zip as of a37d9a2): the
# random networks as before, with the paper's three layouts mixed in (scenario_params.layouts: 15 % of the episodes
# each, flown for the paper's 150 s), because stage 2 still missed consecutive's and split's second gate (its
# validation S 72-81 %) and its 400 s networks never pressed it for time. The entropy bonus of stage 2 stays.
ent_coef: 0.005
scenario_params:
  layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
