# #31: models/configs/ws-local-gap-authors.yaml (the sequencer cloned, DAgger, value fit, PPO with a decaying
# imitation term, the gap reward terms, the local critic, 3 aircraft, the authors' whole setting) with an
# imitation floor: the weight decays to 0.1 and keeps it. Both late collapses of that recipe (with target_kl 0.02
# and without) began after the imitation weight had reached 0, with the action std falling and value-loss spikes.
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
  imitation_final_weight: 0.1
env:
  setting: authors-code
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
