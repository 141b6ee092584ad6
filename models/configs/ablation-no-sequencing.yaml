# Ablation of the sequencing features (README, ablation table): stage 1 of the v3 models with each sensed
# aircraft's route progress, closing speed and closest approach left at zero (the env setting persists through
# the later stages, which change only the reward and the fleet).
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5
  critic: central
env:
  observation:
    sequencing: false
