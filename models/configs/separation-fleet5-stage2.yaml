# single-stage2.yaml's separation terms at 5 aircraft.
base: single-stage2.yaml
n_agents: 5
