# A network file's curriculum (#24) as one staged recipe: its routes at 5 aircraft with the centralised critic,
# then the file's 20 aircraft, half the budget each.
#   corridorsb3 train --scenario scenarios/networks/two-inflows.yaml --recipe models/configs/network-curriculum.yaml --max-minutes 58
base: network-stage1.yaml
total_timesteps: 40000000
stages:
  - {name: routes, share: 1}
  - {name: fleet, share: 1, n_agents: 20}
