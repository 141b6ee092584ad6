# Stage 2 of the v2 consecutive and split models, resumed from the v1 models (models/MANIFEST.json): twice the
# default separation and conflict weights, the separation term felt 150 m before the 300 m minimum, and 5
# aircraft per episode instead of 3 (fleet-size curriculum). The total comes from --timesteps.
n_agents: 5
env:
  reward:
    separation: 2.0
    separation_margin_m: 150.0
    conflict: 2.0
