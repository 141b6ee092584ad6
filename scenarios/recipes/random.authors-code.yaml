# The generalist in setting authors-code, in two stages: random networks alone with the local critic, then the
# paper's three layouts mixed in (15 % of the episodes each) under an entropy bonus.
base: warm-start.yaml
total_timesteps: 30000000
n_agents: [3, 5, 10]
n_envs: 6
eval_freq: 1000000
eval_episodes: 20
target_kl: 0.02
policy_kwargs: {critic: local}
warm_start: {demo_steps: 400000, dagger_steps: 200000}
env: {setting: authors-code}
stages:
  - {name: networks, share: 0.37}
  - name: layouts
    share: 0.63
    ent_coef: 0.005
    scenario_params:
      layouts: {single: 0.15, consecutive: 0.15, split: 0.15}
