# One policy for any corridor network: ws-local-gap.yaml on the random networks of `--scenario random` (every copy
# flies its own, drawn anew at each reset), mixed fleets of 3, 5 and 10 aircraft, a trust region, a larger warm
# start. Evaluations (which keep .best.zip) fly random networks of their own seeds, disjoint from the held-out suite.
base: ws-local-gap.yaml
n_agents: [3, 5, 10]
n_envs: 6
eval_freq: 1000000
eval_episodes: 20
target_kl: 0.02
warm_start: {demo_steps: 400000, dagger_steps: 200000}
