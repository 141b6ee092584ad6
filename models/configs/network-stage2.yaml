# A network file's second stage: its 20 aircraft.
n_agents: 20
