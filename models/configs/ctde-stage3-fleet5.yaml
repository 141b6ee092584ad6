# Stage 3 of the v3 models, resumed from stage 2: denser traffic, 5 aircraft per episode (the reward comes from
# the resumed stage).
n_agents: 5
