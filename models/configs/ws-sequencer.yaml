# Clone the sequencer (behaviour cloning on 300k of its agent-steps, two DAgger rounds of 150k on the learner's own
# states, a value fit on 100k returns of the clone), then PPO with 3 aircraft, the packaged reward and the
# centralised critic, with an imitation term whose weight decays from 1 to 0 over the first 3M agent-steps.
policy_kwargs:
  log_std_init: -1.0        # the actor's std after cloning: PPO explores from there
  critic: central
warm_start:
  teacher: sequencer
  demo_steps: 300000
  dagger_rounds: 2
  dagger_steps: 150000
  bc_epochs: 10
  value_steps: 100000
  imitation_weight: 1.0
  imitation_decay_steps: 3000000
