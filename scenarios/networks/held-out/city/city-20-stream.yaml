# Held-out city suite (#49): 20 corridors under a stream of 180 aircraft an hour (three
# inflows of 60/h), two merges, two splits, three metered goals. Written by benchmarks/city_layouts.py.
format: 1
name: city-20-stream
corridors:
  - {id: T1, entrance_m: [0, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: T2}
  - {id: T2, entrance_m: [2100, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: {T3: 0.5, U1: 0.5}}
  - {id: T3, entrance_m: [4200, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: T4}
  - {id: U1, entrance_m: [4500, -900], heading_deg: -90, length_m: 1400, width_m: 600, next: U2}
  - {id: U2, entrance_m: [4500, -2900], heading_deg: -90, length_m: 1400, width_m: 600, next: U3}
  - {id: U3, entrance_m: [4500, -4900], heading_deg: -90, length_m: 1200, width_m: 600, goal: G_south}
  - {id: T4, entrance_m: [6300, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: {T5: 0.5, D1: 0.5}}
  - {id: N2, entrance_m: [4602.9, 1324.3], heading_deg: -45, length_m: 1500, width_m: 600, next: T4}
  - {id: N1, entrance_m: [3118, 2809.2], heading_deg: -45, length_m: 1500, width_m: 600, next: N2}
  - {id: T5, entrance_m: [8400, 0], heading_deg: 0, length_m: 1200, width_m: 600, next: T6}
  - {id: T6, entrance_m: [10200, 0], heading_deg: 0, length_m: 1200, width_m: 600, goal: G_east}
  - {id: D1, entrance_m: [8700, 900], heading_deg: 90, length_m: 1400, width_m: 600, next: D2}
  - {id: D2, entrance_m: [8700, 2900], heading_deg: 90, length_m: 1400, width_m: 600, next: D3}
  - {id: D3, entrance_m: [8700, 4900], heading_deg: 90, length_m: 1200, width_m: 600, next: D4}
  - {id: D4, entrance_m: [8700, 6700], heading_deg: 90, length_m: 1000, width_m: 600, goal: G_north}
  - {id: W2, entrance_m: [-2100, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: T1}
  - {id: W1, entrance_m: [-4200, 0], heading_deg: 0, length_m: 1500, width_m: 600, next: W2}
  - {id: S2, entrance_m: [-1697.1, -1324.3], heading_deg: 45, length_m: 1500, width_m: 600, next: T1}
  - {id: S1, entrance_m: [-3182, -2809.2], heading_deg: 45, length_m: 1500, width_m: 600, next: S2}
  - {id: N0, entrance_m: [1986.6, 3940.6], heading_deg: -45, length_m: 1000, width_m: 600, next: N1}
goals:
  - {id: G_east, position_m: [12300, 0], metering_interval_s: 6}
  - {id: G_north, position_m: [8700, 8600], metering_interval_s: 6}
  - {id: G_south, position_m: [4500, -7000], metering_interval_s: 6}
inflows:
  - {id: west, corridor: W1, rate_per_hour: 60}
  - {id: south, corridor: S1, rate_per_hour: 60}
  - {id: north, corridor: N0, rate_per_hour: 60}
episode:
  aircraft: 60
  episode_s: 3600
  max_flight_s: 1800
