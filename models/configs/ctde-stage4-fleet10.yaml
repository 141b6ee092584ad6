# Stage 4 of the v3 models, resumed from stage 3: up to 10 aircraft per episode. Copies take 3, 5 and 10 aircraft
# in turn (6 copies, 36 aircraft per step), so that the policy keeps the sparser skills while it learns the
# densest traffic; the critic block holds 10 aircraft.
n_agents: [3, 5, 10]
n_envs: 6
