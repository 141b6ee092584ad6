# A resumed stage at 3 aircraft.
n_agents: 3
