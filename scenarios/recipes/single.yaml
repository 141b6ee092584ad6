# single, setting paper: the warm start with the imitation term released over the first 1M agent-steps (3M in the
# shipped models' recipes: the policy then learns from the start of PPO), 6M agent-steps (35 minutes here).
base: warm-start-cells.yaml
total_timesteps: 6000000
warm_start: {imitation_decay_steps: 1000000}
