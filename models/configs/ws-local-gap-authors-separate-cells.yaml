# #31: models/configs/ws-local-gap-authors-separate-judged.yaml (the sequencer cloned in the authors' whole setting,
# DAgger, value fit, PPO with a decaying imitation term, the gap terms, the local critic on its own extractor,
# 3 aircraft, the periodic evaluation at 3, 5 and 10) with .best kept on the Table 1 cells of that evaluation
# (then S + C - I), the rule validation applies: S + C alone saturated at 200 and kept the first evaluation.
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
  setting: authors-code
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
