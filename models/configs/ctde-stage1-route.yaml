# Stage 1 of the v3 models (#12; scripts/train_models.sh): learn the route first, with the packaged reward and
# 3 aircraft per episode, with the centralised critic (the actor still sees only what its aircraft senses).
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5
  critic: central
