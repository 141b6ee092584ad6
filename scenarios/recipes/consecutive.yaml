# consecutive, setting paper: the warm start with the imitation term released over the first 1M agent-steps (3M in
# the shipped model's recipe), and an entropy bonus, which holds the action std near 0.4 where without it the std
# decays to 0.1 and T stays on a plateau; 6M agent-steps (35 minutes here).
base: warm-start-cells.yaml
total_timesteps: 6000000
ent_coef: 0.005
warm_start: {imitation_decay_steps: 1000000}
