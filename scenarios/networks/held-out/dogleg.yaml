# A held-out layout (#22's transfer bar): no shipped model trained on it. A 2.0 km southbound corridor, a 45°
# left turn on a 700 m radius, then a 1.4 km south-eastbound corridor and a goal 800 m past its exit.
format: 1
name: dogleg
corridors:
  - {id: C1, entrance_m: [0, 1000], heading_deg: -90, length_m: 2000, width_m: 600, next: C2}
  - {id: C2, entrance_m: [205, -1495], heading_deg: -45, length_m: 1400, width_m: 600, goal: G1}
goals:
  - {id: G1, position_m: [1761, -3051]}
inflows:
  - {id: north, corridor: C1, share: 1.0}
