# Held-out suite (#32), designed: a 1.8 km southbound corridor, a 75° right turn on a 750 m
# radius, a 1.4 km corridor and a goal 800 m past its exit.
format: 1
name: right-turn
corridors:
- id: C1
  entrance_m: [0.0, 900.0]
  heading_deg: -90.0
  length_m: 1800.0
  width_m: 600.0
  next: C2
- id: C2
  entrance_m: [-555.9, -1624.4]
  heading_deg: -165.0
  length_m: 1400.0
  width_m: 600.0
  goal: G1
goals:
- id: G1
  position_m: [-2680.9, -2193.8]
inflows:
- id: in1
  corridor: C1
  share: 1.0
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
episode: {episode_s: 400.0}
