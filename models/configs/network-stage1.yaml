# A network file's first stage: ctde-stage1-route.yaml at 5 aircraft.
base: ctde-stage1-route.yaml
n_agents: 5
