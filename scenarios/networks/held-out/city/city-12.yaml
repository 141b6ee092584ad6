# Held-out city suite (#49): 12 corridors, two feeders merging into a trunk of four, a split into
# two branches of two, two metered goals. Written by benchmarks/city_layouts.py.
format: 1
name: city-12
corridors:
  - {id: T1, entrance_m: [0, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: T2}
  - {id: T2, entrance_m: [2100, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: T3}
  - {id: T3, entrance_m: [4200, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: T4}
  - {id: T4, entrance_m: [6300, 0], heading_deg: 0, length_m: 1200, width_m: 600, next: {A1: 0.6, B1: 0.4}}
  - {id: A1, entrance_m: [8136.4, 263.6], heading_deg: 45, length_m: 1400, width_m: 600, next: A2}
  - {id: A2, entrance_m: [9762.7, 1517.2], heading_deg: 0, length_m: 1400, width_m: 600, goal: G_east}
  - {id: B1, entrance_m: [8400, -900], heading_deg: -90, length_m: 1400, width_m: 600, next: B2}
  - {id: B2, entrance_m: [8400, -2900], heading_deg: -90, length_m: 1400, width_m: 600, goal: G_south}
  - {id: W2, entrance_m: [-2100, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: T1}
  - {id: W1, entrance_m: [-4200, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: W2}
  - {id: S2, entrance_m: [-1697.1, -1324.3], heading_deg: 45, length_m: 1500, width_m: 600, next: T1}
  - {id: S1, entrance_m: [-3182, -2809.2], heading_deg: 45, length_m: 1500, width_m: 600, next: S2}
goals:
  - {id: G_east, position_m: [12062.7, 1517.2], metering_interval_s: 6}
  - {id: G_south, position_m: [8400, -5200], metering_interval_s: 6}
inflows:
  - {id: west, corridor: W1, share: 0.5}
  - {id: south, corridor: S1, share: 0.5}
episode:
  aircraft: 40
  episode_s: 600
