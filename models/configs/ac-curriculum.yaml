# The authors-code models' curriculum (#21) as one staged recipe, with the authors' aircraft: the route at 3
# aircraft, then 5, then mixed fleets of 3, 5 and 10, then 3 again. Shares of 58 minutes: 20, 16, 12 and 10.
#   corridorsb3 train --scenario single --recipe models/configs/ac-curriculum.yaml --max-minutes 58
base: ac-stage1-route.yaml
total_timesteps: 9000000
stages:
  - {name: route, share: 20}
  - {name: fleet5, share: 16, n_agents: 5}
  - {name: mixed, share: 12, n_agents: [3, 5, 10], n_envs: 6}
  - {name: fleet3, share: 10, n_agents: 3}
