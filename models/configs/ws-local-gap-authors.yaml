# #31: the recipe of models/configs/ws-local-gap.yaml (clone the sequencer, DAgger, value fit, PPO with a decaying
# imitation term, the gap reward terms, the local critic, 3 aircraft) in the authors' whole setting: their
# aircraft, no metering, their spawn (env.setting: authors-code); the teacher flies with its constants derived
# from that setting.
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
  setting: authors-code
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
