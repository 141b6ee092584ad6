# Stage 1 of the network model (#24; scripts/train_network.sh): the routes of the example network with 5 aircraft
# per episode, the packaged reward and the centralised critic (the actor still sees only what its aircraft senses).
n_agents: 5
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5
  critic: central
