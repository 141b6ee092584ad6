# The built-in `consecutive` scenario as a network file: flies bit-identically to the plugin.
format: 1
name: consecutive
corridors:
  - {id: C1, entrance_m: [0, 1000], heading_deg: -90, length_m: 2000, width_m: 600, next: C2}
  - {id: C2, entrance_m: [700, -1700], heading_deg: 0, length_m: 1200, width_m: 600, goal: G1}
goals:
  - {id: G1, position_m: [2700, -1700]}
inflows:
  - {id: north, corridor: C1, share: 1.0}
