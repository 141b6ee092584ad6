# Stage 2 of the v2 models: the same reward, 5 aircraft per episode, so that the policy sees denser traffic
# than the paper's 3 (fleet-size curriculum). The total comes from --timesteps. Resumed from stage 1 with --resume; only the keys a stage may
# change apply (corridorsb3.learn.training.STAGED_KEYS); the reward comes from stage 1 unless set here.
n_agents: 5
