# Ablation of ctde-curriculum.yaml: one stage with its last stage's fleets and separation terms from the start.
base: ctde-stage1-route.yaml
total_timesteps: 8000000
n_agents: [3, 5, 10]
n_envs: 6
env:
  reward: {separation: 2.0, separation_margin_m: 150.0, conflict: 2.0}
