# Held-out suite (#32), designed: three 1.5 km feeders, one from each side on 75° turns
# (750 m radius) and one straight on (400 m gap), merge into a 1.8 km eastbound trunk; one
# goal 900 m past it. Three inflows of equal share.
format: 1
name: merge-3
corridors:
- id: T1
  entrance_m: [0.0, 0.0]
  heading_deg: 0.0
  length_m: 1800.0
  width_m: 600.0
  goal: G1
- id: F1
  entrance_m: [-1112.7, 2004.8]
  heading_deg: -75.0
  length_m: 1500.0
  width_m: 600.0
  next: T1
- id: F2
  entrance_m: [-1900.0, 0.0]
  heading_deg: 0.0
  length_m: 1500.0
  width_m: 600.0
  next: T1
- id: F3
  entrance_m: [-1112.7, -2004.8]
  heading_deg: 75.0
  length_m: 1500.0
  width_m: 600.0
  next: T1
goals:
- id: G1
  position_m: [2700.0, 0.0]
inflows:
- id: in1
  corridor: F1
  share: 0.333333
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
- id: in2
  corridor: F2
  share: 0.333333
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
- id: in3
  corridor: F3
  share: 0.333334
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
episode: {episode_s: 400.0}
