# Stage 2 of the single-corridor model (see models/MANIFEST.json): after learning to fly the corridor with the
# default weights, resume with stronger separation and conflict terms, felt 150 m before the minimum.
env:
  reward:
    separation: 2.0
    separation_margin_m: 150.0
    conflict: 2.0
