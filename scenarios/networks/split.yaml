# The built-in `split` scenario as a network file: flies bit-identically to the plugin.
format: 1
name: split
corridors:
  - {id: C1, entrance_m: [0, 1000], heading_deg: -90, length_m: 2000, width_m: 600, next: {C2: 0.5, C3: 0.5}}
  - {id: C2, entrance_m: [700, -1700], heading_deg: 0, length_m: 1200, width_m: 600, goal: east}
  - {id: C3, entrance_m: [-700, -1700], heading_deg: 180, length_m: 1200, width_m: 600, goal: west}
goals:
  - {id: east, position_m: [2700, -1700]}
  - {id: west, position_m: [-2700, -1700]}
inflows:
  - {id: north, corridor: C1, share: 1.0}
