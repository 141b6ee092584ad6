# Ablation of the curriculum (README, ablation table): one stage with the last stage's settings from the start:
# the stronger separation and conflict terms and 3, 5 and 10 aircraft, for the whole budget.
n_agents: [3, 5, 10]
n_envs: 6
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5
  critic: central
env:
  reward:
    separation: 2.0
    separation_margin_m: 150.0
    conflict: 2.0
