# The #22 recipe after its ablation (docs/results.md): models/configs/ws-sequencer-gap.yaml (clone the sequencer,
# DAgger, value fit, PPO with a decaying imitation term and the gap reward terms, 3 aircraft) with the local
# critic, which met more cells on validation than the centralised one at the same wall time.
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -1.0        # the actor's std after cloning: PPO explores from there
  critic: local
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
