# Stage 1 of the city-scale generalist (#49). Today's generalist (models/general.zip, general-layouts.yaml) carried
# onto observation layout 3 (the route ahead instead of the final goal, the aircraft's own limits; its weights kept
# feature by feature, corridorsb3/learn/transfer.py), then PPO without a teacher at a fine-tuning step size (its
# recipe's lin_3e-4 drifted it away: S at 10 aircraft on consecutive fell from 98.5 to 74.5 % in 5M agent-steps),
# no entropy bonus, on random networks with city-scale draws (30 %, 8-20 corridors, 900 s), small draws (40 %) and
# the paper's three layouts (10 % each, 150 s), fleets of 3 to 20.
base: general-layouts.yaml
init_from: models/general.zip
warm_start: {teacher: none}
policy_kwargs: {log_std_init: -1.0}
learning_rate: lin_1.0e-4
ent_coef: 0.0
env:
  observation: {layout: 3}
n_agents: [3, 5, 10, 20]
eval_agents: [5, 10, 20]
scenario_params:
  layouts: {single: 0.1, consecutive: 0.1, split: 0.1}
  city: 0.3
  aircraft: 20
