# Stage 1 of the authors-code models (scripts/train_authors_code.sh): the v4 recipe's first stage (the route,
# 3 aircraft, the packaged reward, the centralised critic) flown with the agility of the authors' code, which
# every later stage keeps (a resumed run keeps its env unless a stage sets it).
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5
  critic: central
env:
  aircraft: authors-code
