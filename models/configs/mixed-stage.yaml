# A resumed stage on mixed fleets: the env copies take 3, 5 and 10 aircraft in turn.
n_agents: [3, 5, 10]
n_envs: 6
