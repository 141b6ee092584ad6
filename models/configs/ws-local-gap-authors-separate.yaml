# #31: models/configs/ws-local-gap-authors.yaml (the sequencer cloned, DAgger, value fit, PPO with a decaying
# imitation term, the gap reward terms, 3 aircraft, the authors' whole setting) with the value function on a
# features extractor of its own (critic: separate). With the shared extractor of `critic: local`, the value loss
# (1-100 against a policy loss near 0.01) moves the actor through the shared weights, outside PPO's clip; once
# the imitation term stops holding the actor (weight 0 at 3M steps) the runs collapsed.
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -1.0        # the actor's std after cloning: PPO explores from there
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
  setting: authors-code
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
