# Stage 2 of the v3 models, resumed from stage 1 with --resume: ramp the separation and conflict weights (twice
# the defaults, the separation term felt 150 m before the 300 m minimum), still 3 aircraft per episode.
n_agents: 3
env:
  reward:
    separation: 2.0
    separation_margin_m: 150.0
    conflict: 2.0
