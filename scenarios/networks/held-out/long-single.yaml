# A held-out layout (#22's transfer bar): no shipped model trained on it. One 2.4 km corridor flown at 30°
# (north-east of east), then a goal 1 km past its exit: longer than `single`'s 1.6 km, in another direction.
format: 1
name: long-single
corridors:
  - {id: C1, entrance_m: [0, 0], heading_deg: 30, length_m: 2400, width_m: 600, goal: G1}
goals:
  - {id: G1, position_m: [2944, 1700]}
inflows:
  - {id: west, corridor: C1, share: 1.0}
