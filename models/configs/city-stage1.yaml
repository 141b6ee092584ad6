# Stage 1 of the city-scale generalist (#49). Today's generalist (models/general.zip, general-layouts.yaml) carried
# onto observation layout 3 (the route ahead instead of the final goal, the aircraft's own limits; its weights kept
# feature by feature, corridorsb3/learn/transfer.py), then PPO without a teacher on random networks with mixed
# aircraft types (paper 0.7, light 0.3), fleets of 3 to 20 and the paper's three layouts mixed in (15 % each).
base: general-layouts.yaml
init_from: models/general.zip
warm_start: {teacher: none}
policy_kwargs: {log_std_init: -1.0}
env:
  observation: {layout: 3}
  aircraft_mix: {paper: 0.7, light: 0.3}
n_agents: [3, 5, 10, 20]
eval_agents: [5, 10, 20]
scenario_params:
  layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
  aircraft: 20
