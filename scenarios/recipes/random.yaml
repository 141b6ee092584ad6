# The generalist: random networks (each copy draws its own at every reset) with the paper's three layouts mixed in
# (15 % of the episodes each), mixed fleets of 3, 5 and 10 aircraft, a trust region (target_kl 0.02) and an entropy
# bonus. Its evaluations fly random networks of their own seeds, disjoint from the held-out suite. About 2 hours here.
base: warm-start.yaml
total_timesteps: 20000000
n_agents: [3, 5, 10]
n_envs: 6
eval_freq: 1000000
eval_episodes: 20
target_kl: 0.02
ent_coef: 0.005
warm_start: {demo_steps: 400000, dagger_steps: 200000}
scenario_params:
  layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
