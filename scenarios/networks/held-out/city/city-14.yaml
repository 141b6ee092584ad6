# Held-out city suite (#49): 14 corridors, three feeders, two merges (T1, T3), a split at T4,
# two metered goals. Written by benchmarks/city_layouts.py.
format: 1
name: city-14
corridors:
  - {id: T1, entrance_m: [0, 0], heading_deg: 0, length_m: 1400, width_m: 600, next: T2}
  - {id: T2, entrance_m: [2000, 0], heading_deg: 0, length_m: 1400, width_m: 600, next: T3}
  - {id: T3, entrance_m: [4000, 0], heading_deg: 0, length_m: 1400, width_m: 600, next: T4}
  - {id: T4, entrance_m: [6000, 0], heading_deg: 0, length_m: 1400, width_m: 600, next: {E1: 0.5, D1: 0.5}}
  - {id: E1, entrance_m: [8000, 0], heading_deg: 0, length_m: 1400, width_m: 600, goal: G_east}
  - {id: D1, entrance_m: [8300, -900], heading_deg: -90, length_m: 1300, width_m: 600, next: D2}
  - {id: D2, entrance_m: [8300, -2800], heading_deg: -90, length_m: 1300, width_m: 600, next: D3}
  - {id: D3, entrance_m: [8300, -4700], heading_deg: -90, length_m: 1000, width_m: 600, goal: G_south}
  - {id: W2, entrance_m: [-2000, 0], heading_deg: 0, length_m: 1400, width_m: 600, next: T1}
  - {id: W1, entrance_m: [-4000, 0], heading_deg: 0, length_m: 1400, width_m: 600, next: W2}
  - {id: S2, entrance_m: [-1626.3, -1253.6], heading_deg: 45, length_m: 1400, width_m: 600, next: T1}
  - {id: S1, entrance_m: [-3040.5, -2667.8], heading_deg: 45, length_m: 1400, width_m: 600, next: S2}
  - {id: N2, entrance_m: [2373.7, 1253.6], heading_deg: -45, length_m: 1400, width_m: 600, next: T3}
  - {id: N1, entrance_m: [959.5, 2667.8], heading_deg: -45, length_m: 1400, width_m: 600, next: N2}
goals:
  - {id: G_east, position_m: [10300, 0], metering_interval_s: 6}
  - {id: G_south, position_m: [8300, -6600], metering_interval_s: 6}
inflows:
  - {id: west, corridor: W1, share: 0.4}
  - {id: south, corridor: S1, share: 0.3}
  - {id: north, corridor: N1, share: 0.3}
episode:
  aircraft: 40
  episode_s: 600
