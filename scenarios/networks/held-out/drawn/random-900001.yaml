# Drawn by corridorsb3's network generator (version 1), seed 900001: 3 inflow(s), a chain of 3, a goal.
format: 1
name: random-900001
corridors:
- id: T1
  entrance_m: [0.0, 0.0]
  heading_deg: 6.714
  length_m: 1717.5
  width_m: 600.0
  next: T2
- id: T2
  entrance_m: [2533.5, 953.9]
  heading_deg: 77.879
  length_m: 1338.2
  width_m: 600.0
  next: T3
- id: T3
  entrance_m: [3357.5, 2785.1]
  heading_deg: 9.958
  length_m: 1896.7
  width_m: 600.0
  goal: G1
- id: F1
  entrance_m: [-1079.5, 2048.8]
  heading_deg: -77.674
  length_m: 1551.2
  width_m: 600.0
  next: T1
- id: F2
  entrance_m: [-1919.3, -225.9]
  heading_deg: 6.714
  length_m: 1545.3
  width_m: 600.0
  next: T1
- id: F3
  entrance_m: [-495.1, -2935.2]
  heading_deg: 96.632
  length_m: 2026.4
  width_m: 600.0
  next: T1
goals:
- id: G1
  position_m: [6157.7, 3276.8]
inflows:
- id: in1
  corridor: F1
  share: 0.333333
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0, heading_noise_rad: 0.35}
- id: in2
  corridor: F2
  share: 0.333333
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0, heading_noise_rad: 0.35}
- id: in3
  corridor: F3
  share: 0.333334
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0, heading_noise_rad: 0.35}
episode: {episode_s: 400.0}
