# A mixed-density stage of the v2 models, resumed from an earlier stage with --resume: env copies take 3, 5 and
# 10 aircraft in turn (6 copies, 36 aircraft per step), so that one policy keeps the 3-aircraft skills while it
# learns denser traffic. The reward comes from the resumed stage. The total comes from --timesteps.
n_agents: [3, 5, 10]
n_envs: 6
