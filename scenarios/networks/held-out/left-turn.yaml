# Held-out suite (#32), designed: a 2.0 km southbound corridor, a 60° left turn on an 800 m
# radius, a 1.6 km corridor and a goal 900 m past its exit.
format: 1
name: left-turn
corridors:
- id: C1
  entrance_m: [0.0, 1000.0]
  heading_deg: -90.0
  length_m: 2000.0
  width_m: 600.0
  next: C2
- id: C2
  entrance_m: [400.0, -1692.8]
  heading_deg: -30.0
  length_m: 1600.0
  width_m: 600.0
  goal: G1
goals:
- id: G1
  position_m: [2565.1, -2942.8]
inflows:
- id: in1
  corridor: C1
  share: 1.0
  spawn: {gap_m: 400.0, depth_m: 1800.0, width_m: 1500.0}
episode: {episode_s: 400.0}
