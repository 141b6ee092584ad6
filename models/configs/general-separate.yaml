# #32/#31: models/configs/general.yaml (the generalist's recipe: random networks, mixed fleets of 3, 5 and 10,
# target_kl 0.02) with the value function on a features extractor of its own (critic: separate; see
# models/configs/ws-local-gap-authors-separate.yaml for why).
n_agents: [3, 5, 10]
n_envs: 6
eval_freq: 1000000
eval_episodes: 20
policy_kwargs:
  embed_dim: 32
  n_heads: 2
  net_arch: {pi: [64], vf: [64]}
  log_std_init: -1.0        # the actor's std after cloning: PPO explores from there
  critic: separate
warm_start:
  teacher: sequencer
  demo_steps: 400000
  dagger_rounds: 2
  dagger_steps: 200000
  bc_epochs: 10
  value_steps: 100000
  imitation_weight: 1.0
  imitation_decay_steps: 3000000
env:
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
target_kl: 0.02
