# Stage 2 of the network model: the file's own 20 aircraft per episode (resumed from stage 1).
n_agents: 20
