# #31: ws-local-gap-separate-cells.yaml (paper) with an entropy bonus, against the action std's decay to 0.09-0.14
# that left T on a plateau.
eval_agents: [3, 5, 10]
eval_freq: 500000
eval_score: paper-cells
ent_coef: 0.005
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -1.0
  critic: separate
warm_start:
  teacher: sequencer
  demo_steps: 300000
  dagger_rounds: 2
  dagger_steps: 150000
  bc_epochs: 10
  value_steps: 100000
  imitation_weight: 1.0
  imitation_decay_steps: 3000000
env:
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
