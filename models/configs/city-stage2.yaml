# Stage 2 of the city-scale generalist (#49), resumed from stage 1 (--resume): city-scale draws (8-20 corridors,
# merges, branches, rejoins; 30 % of the episodes, 900 s each) beside the small draws and the paper's three layouts
# (15 % each), fleets of 3 to 40. Evaluations (which keep .best.zip) fly 10 episodes at 10 and 40 aircraft.
n_agents: [3, 5, 10, 20, 40]
eval_agents: [10, 40]
eval_freq: 2000000
eval_episodes: 10
scenario_params:
  layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
  city: 0.3
  aircraft: 40
