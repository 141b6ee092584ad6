# #31 item 4: the `paper` preset's recipe (models/configs/ws-local-gap.yaml: the sequencer cloned, DAgger, value
# fit, PPO with a decaying imitation term, the gap reward terms, 3 aircraft) with the value function on a features
# extractor of its own (critic: separate; models/configs/ws-local-gap-authors-separate.yaml says why), and the
# periodic evaluation (which keeps .best.zip) on the fleet sizes a model is judged on, with .best kept on the
# Table 1 cells of that evaluation (then S + C - I), the rule validation applies.
eval_agents: [3, 5, 10]
eval_freq: 500000
eval_score: paper-cells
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
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
