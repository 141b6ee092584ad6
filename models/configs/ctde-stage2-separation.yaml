# The v-models' second stage: single-stage2.yaml's separation terms at 3 aircraft.
base: single-stage2.yaml
n_agents: 3
