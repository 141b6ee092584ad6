# #22 item 6 ablation (scripts/ablation_warm.sh): models/configs/ws-sequencer-gap.yaml, the recipe of the shipped
# single model, with one ingredient changed: the packaged reward (no gate segments, headway or leader-speed terms).
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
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
