# Held-out suite (#32), designed: a 2.0 km southbound trunk that splits three ways: 70° left and
# right on 750 m radii, and straight on after 400 m; 1.2 km branches, each to its own goal
# 800 m past its exit, a third of the traffic each.
format: 1
name: split-3
corridors:
- id: T1
  entrance_m: [0.0, 1000.0]
  heading_deg: -90.0
  length_m: 2000.0
  width_m: 600.0
  next: {B1: 0.333333, B2: 0.333333, B3: 0.333334}
- id: B1
  entrance_m: [493.5, -1704.8]
  heading_deg: -20.0
  length_m: 1200.0
  width_m: 600.0
  goal: G1
- id: B2
  entrance_m: [0.0, -1400.0]
  heading_deg: -90.0
  length_m: 1200.0
  width_m: 600.0
  goal: G2
- id: B3
  entrance_m: [-493.5, -1704.8]
  heading_deg: -160.0
  length_m: 1200.0
  width_m: 600.0
  goal: G3
goals:
- id: G1
  position_m: [2372.9, -2388.8]
- id: G2
  position_m: [0.0, -3400.0]
- id: G3
  position_m: [-2372.9, -2388.8]
inflows:
- id: in1
  corridor: T1
  share: 1.0
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
episode: {episode_s: 400.0}
