# Held-out suite (#32), designed: a chain of three corridors with turns both ways: 1.6 km
# southbound, 50° left on 700 m, 1.4 km, 80° right on 850 m, 1.4 km, then a goal 900 m past.
format: 1
name: chain-3
corridors:
- id: C1
  entrance_m: [0.0, 800.0]
  heading_deg: -90.0
  length_m: 1600.0
  width_m: 600.0
  next: C2
- id: C2
  entrance_m: [250.0, -1336.2]
  heading_deg: -40.0
  length_m: 1400.0
  width_m: 600.0
  next: C3
- id: C3
  entrance_m: [1512.2, -3312.2]
  heading_deg: -120.0
  length_m: 1400.0
  width_m: 600.0
  goal: G1
goals:
- id: G1
  position_m: [362.2, -5304.1]
inflows:
- id: in1
  corridor: C1
  share: 1.0
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
episode: {episode_s: 400.0}
