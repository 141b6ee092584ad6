# Ablation of the centralised critic (README, ablation table): stage 1 of the v3 models with a local critic
# (the value function sees what the actor sees); the later stages are unchanged.
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5
  critic: local
