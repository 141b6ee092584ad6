# PPO hyperparameters shared by every scenario, rl-baselines3-zoo style; a scenario changes some of them through
# its `default_hyperparams()` hook (single: total_timesteps 1.5M). Every value is used by corridorsb3.learn.training;
# `corridorsb3 train --config FILE.yaml` overrides any of them. "lin_X" is a schedule
# that decays linearly from X to 0 over training. Timestep counts are agent-steps (one aircraft, one step).
n_agents: 3                # aircraft per episode
n_envs: 8                  # env copies; the vector has n_envs * n_agents sub-envs
vec: batched               # training vector: batched (FleetVecEnv on the engine) or supersuit (reference)
deconfliction: none        # tactical layer in the training loop: none, mvp or cbf (batched vector only)
deconfliction_penalty: 0.0 # reward cost of the layer's squared correction per step
total_timesteps: 4500000
policy: graph              # graph (GraphAttentionExtractor) or mlp
policy_kwargs:
  embed_dim: 32            # graph only
  n_heads: 2               # graph only
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -0.5      # initial action std 0.6 of the [-1, 1] range
learning_rate: lin_3.0e-4
n_steps: 256               # per sub-env and rollout
batch_size: 1536
n_epochs: 8
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
eval_freq: 250000          # agent-steps between evaluations
eval_episodes: 20
checkpoint_minutes: 5.0
torch_threads: 1           # fastest on this 2-core machine (benchmarks/train_speed.py)
eval_agents: null          # fleet sizes of the periodic evaluation (and .best), e.g. [3, 5, 10]; null: training's
eval_score: success-conformance  # what .best is kept on: mean S + C, or paper-cells (Table 1 cells, then S + C - I)
target_kl: null            # SB3's early stop of an update at approx KL > 1.5 x this; null: every epoch
compile: false             # torch.compile the policy for training (benchmarks/train_speed.py --compile)
env: {}                    # EnvConfig overrides, e.g. {reward: {goal: 20.0}}
scenario_params: {}        # the scenario's dataclass fields
warm_start: {}             # imitation warm start, e.g. {teacher: sequencer} (corridorsb3.learn.imitation)
init_from: null             # a model zip a fresh run starts from (corridorsb3.learn.transfer); null: random weights
