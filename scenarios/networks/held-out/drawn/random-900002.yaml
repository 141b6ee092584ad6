# Drawn by corridorsb3's network generator (version 1), seed 900002: 1 inflow(s), a chain of 1, a split into 3.
format: 1
name: random-900002
corridors:
- id: T1
  entrance_m: [0.0, 0.0]
  heading_deg: -7.261
  length_m: 1884.2
  width_m: 600.0
  next: {B1: 0.333333, B2: 0.333333, B3: 0.333334}
- id: B1
  entrance_m: [2696.6, 164.5]
  heading_deg: 59.157
  length_m: 1954.8
  width_m: 600.0
  goal: G1
- id: B2
  entrance_m: [2253.8, -287.2]
  heading_deg: -7.261
  length_m: 1409.7
  width_m: 600.0
  goal: G2
- id: B3
  entrance_m: [2585.4, -1123.3]
  heading_deg: -94.772
  length_m: 1632.6
  width_m: 600.0
  goal: G3
goals:
- id: G1
  position_m: [4196.2, 2675.9]
- id: G2
  position_m: [4534.0, -577.7]
- id: G3
  position_m: [2369.9, -3704.6]
inflows:
- id: in1
  corridor: T1
  share: 1.0
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0, heading_noise_rad: 0.35}
episode: {episode_s: 400.0}
