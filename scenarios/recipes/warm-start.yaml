# Clone the sequencer (behaviour cloning on 300k of its agent-steps, two DAgger rounds of 150k on the learner's own
# states, a value fit on 100k returns of the clone), then PPO with an imitation term whose weight decays from 1 to 0
# over the first 3M agent-steps; the gap reward terms; the critic on a features extractor of its own, so that the
# value loss cannot move the actor outside PPO's clip (docs/stack-pitfalls.md).
total_timesteps: 10000000
compile: true              # 15 % faster updates; without a C++ compiler: corridorsb3 train ... --no-compile
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -1.0       # the actor's std after cloning: PPO explores from there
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
