# A straight route of 8 corridors of 3 km (26.5 km from the spawn to the goal): farther than observation layout 2's
# goal feature reaches (clip 10 x position_scale_m 2 km = 20 km). Written for the layout-3 tests.
format: 1
name: long-straight
corridors:
  - {id: C1, entrance_m: [0, 0], heading_deg: 0, length_m: 3000, width_m: 600, next: C2}
  - {id: C2, entrance_m: [3300, 0], heading_deg: 0, length_m: 3000, width_m: 600, next: C3}
  - {id: C3, entrance_m: [6600, 0], heading_deg: 0, length_m: 3000, width_m: 600, next: C4}
  - {id: C4, entrance_m: [9900, 0], heading_deg: 0, length_m: 3000, width_m: 600, next: C5}
  - {id: C5, entrance_m: [13200, 0], heading_deg: 0, length_m: 3000, width_m: 600, next: C6}
  - {id: C6, entrance_m: [16500, 0], heading_deg: 0, length_m: 3000, width_m: 600, next: C7}
  - {id: C7, entrance_m: [19800, 0], heading_deg: 0, length_m: 3000, width_m: 600, next: C8}
  - {id: C8, entrance_m: [23100, 0], heading_deg: 0, length_m: 3000, width_m: 600, goal: G}
goals:
  - {id: G, position_m: [27000, 0]}
inflows:
  - {id: west, corridor: C1, share: 1.0, spawn: {gap_m: 400, depth_m: 1500, width_m: 1500}}
episode:
  aircraft: 5
  episode_s: 900
