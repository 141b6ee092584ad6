# A first stage with single-stage2.yaml's separation terms from the start and a stronger progress term, 3M steps.
base: single-stage2.yaml
total_timesteps: 3000000
env:
  reward: {progress_per_km: 10.0}
