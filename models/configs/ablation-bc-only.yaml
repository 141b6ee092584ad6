# Ablation (#22 item 6): the warm start alone, no PPO to speak of (one rollout, imitation weight 0), with DAgger;
# models/configs/ablation-bc-no-dagger.yaml is the same without DAgger.
policy_kwargs: {embed_dim: 32, n_heads: 2, net_arch: {pi: [64], vf: [64]}, log_std_init: -0.5, critic: central}
warm_start: {teacher: sequencer, demo_steps: 300000, dagger_rounds: 2, dagger_steps: 150000, bc_epochs: 10,
             value_steps: 0, log_std: -1.0, imitation_weight: 0.0}
