# Ablation of ws-sequencer-gap.yaml: no warm start (PPO from scratch) with the same reward.
base: ctde-stage1-route.yaml
env:
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
