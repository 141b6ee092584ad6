# The v-models' curriculum as one staged recipe: the route at 3 aircraft, the separation terms, 5 aircraft, then
# mixed fleets of 3, 5 and 10. Shares of 59 minutes: 22, 12, 12 and 13 (3.0M, 4.6M, 6.2M, 8.0M agent-steps).
#   corridorsb3 train --scenario single --recipe models/configs/ctde-curriculum.yaml --max-minutes 59
base: ctde-stage1-route.yaml
total_timesteps: 8000000
stages:
  - {name: route, share: 22}
  - name: separation
    share: 12
    n_agents: 3
    env:
      reward: {separation: 2.0, separation_margin_m: 150.0, conflict: 2.0}
  - {name: fleet5, share: 12, n_agents: 5}
  - {name: mixed, share: 13, n_agents: [3, 5, 10], n_envs: 6}
