# #22 item 6 ablation (scripts/ablation_warm.sh): models/configs/ws-sequencer-gap.yaml, the recipe of the shipped
# single model, with one ingredient changed: no warm start (PPO from scratch, the same reward and critic).
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5
  critic: central
env:
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
