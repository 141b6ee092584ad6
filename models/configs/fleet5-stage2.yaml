# A resumed stage at 5 aircraft.
n_agents: 5
