# Ablation (#22 item 6): behaviour cloning of the sequencer without DAgger, no PPO to speak of (one rollout).
policy_kwargs: {embed_dim: 32, n_heads: 2, net_arch: {pi: [64], vf: [64]}, log_std_init: -0.5, critic: central}
warm_start: {teacher: sequencer, demo_steps: 600000, dagger_rounds: 0, bc_epochs: 10, value_steps: 0,
             log_std: -1.0, imitation_weight: 0.0}
