# Stage 1 of the v2 models (see models/MANIFEST.json): learn the corridor and the spacing together, with 3
# aircraft per episode. Progress towards the reference point is worth twice the default, so that the stronger
# separation and conflict terms (felt 150 m before the 300 m minimum) do not stop the policy from flying.
total_timesteps: 3000000
env:
  reward:
    progress_per_km: 10.0
    separation: 2.0
    separation_margin_m: 150.0
    conflict: 2.0
