# Held-out suite (#32), designed: two inflows whose 1.6 km feeders merge on 60° turns
# (750 m radius) into a 1.6 km northbound trunk, which splits into two 1.2 km branches
# on 60° turns (750 m), each to its own goal 800 m past its exit.
format: 1
name: two-inflows-split
corridors:
- id: T1
  entrance_m: [0.0, 0.0]
  heading_deg: 90.0
  length_m: 1600.0
  width_m: 600.0
  next: {B1: 0.5, B2: 0.5}
- id: B1
  entrance_m: [-375.0, 2249.5]
  heading_deg: 150.0
  length_m: 1200.0
  width_m: 600.0
  goal: G1
- id: B2
  entrance_m: [375.0, 2249.5]
  heading_deg: 30.0
  length_m: 1200.0
  width_m: 600.0
  goal: G2
- id: F1
  entrance_m: [-1760.6, -1449.5]
  heading_deg: 30.0
  length_m: 1600.0
  width_m: 600.0
  next: T1
- id: F2
  entrance_m: [1760.6, -1449.5]
  heading_deg: 150.0
  length_m: 1600.0
  width_m: 600.0
  next: T1
goals:
- id: G1
  position_m: [-2107.1, 3249.5]
- id: G2
  position_m: [2107.1, 3249.5]
inflows:
- id: in1
  corridor: F1
  share: 0.5
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
- id: in2
  corridor: F2
  share: 0.5
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
episode: {episode_s: 400.0}
