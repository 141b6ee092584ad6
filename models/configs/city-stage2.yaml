# Stage 2 of the city-scale generalist (#49), resumed from stage 1 (--resume): city-scale draws (8-20 corridors,
# merges, branches, rejoins; 40 % of the episodes, 900 s each) beside the small draws (30 %, their spawn areas 2.4 km
# deep so that a one-inflow draw holds 40 aircraft) and the paper's three layouts (10 % each, 150 s), fleets of 3 to
# 40. Evaluations (which keep .best.zip) fly 10 episodes at 10 and 40 aircraft.
n_agents: [3, 5, 10, 20, 40]
eval_agents: [10, 40]
eval_freq: 2000000
eval_episodes: 10
scenario_params:
  layouts: {single: 0.1, consecutive: 0.1, split: 0.1}
  city: 0.4
  aircraft: 40
  spawn_depth_m: 2400
