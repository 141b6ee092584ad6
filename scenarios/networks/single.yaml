# The built-in `single` scenario as a network file: flies bit-identically to the plugin (tests/sim/test_network.py).
format: 1
name: single
corridors:
  - {id: C1, entrance_m: [0, 800], heading_deg: -90, length_m: 1600, width_m: 600, goal: G1}
goals:
  - {id: G1, position_m: [0, -1800]}
inflows:
  - {id: north, corridor: C1, share: 1.0}
