# An 18-corridor network under a stream of 180 aircraft an hour (three inflows of 60/h), for the tests and the
# #48 measurement: two merges (T1, T4), two splits (T2, T4), three metered goals. Laid out by a script from turns of
# 900 m radius (corridorsb3.sim.generator.turn_end); no policy or controller was tuned on it.
format: 1
name: city-18-stream
corridors:
  - {id: W1, entrance_m: [-4200.0, 0.0], heading_deg: 0, length_m: 1500, width_m: 600, next: W2}
  - {id: W2, entrance_m: [-2100.0, 0.0], heading_deg: 0, length_m: 1500, width_m: 600, next: T1}
  - {id: S1, entrance_m: [-3182.0, -2809.2], heading_deg: 45, length_m: 1500, width_m: 600, next: S2}
  - {id: S2, entrance_m: [-1697.1, -1324.3], heading_deg: 45, length_m: 1500, width_m: 600, next: T1}
  - {id: N1, entrance_m: [3118.0, 2809.2], heading_deg: -45, length_m: 1500, width_m: 600, next: N2}
  - {id: N2, entrance_m: [4602.9, 1324.3], heading_deg: -45, length_m: 1500, width_m: 600, next: T4}
  - {id: T1, entrance_m: [0.0, 0.0], heading_deg: 0, length_m: 1500, width_m: 600, next: T2}
  - {id: T2, entrance_m: [2100.0, 0.0], heading_deg: 0, length_m: 1500, width_m: 600, next: {T3: 0.5, U1: 0.5}}
  - {id: T3, entrance_m: [4200.0, 0.0], heading_deg: 0, length_m: 1500, width_m: 600, next: T4}
  - {id: T4, entrance_m: [6300.0, 0.0], heading_deg: 0, length_m: 1500, width_m: 600, next: {T5: 0.5, D1: 0.5}}
  - {id: T5, entrance_m: [8400.0, 0.0], heading_deg: 0, length_m: 1200, width_m: 600, next: T6}
  - {id: T6, entrance_m: [10200.0, 0.0], heading_deg: 0, length_m: 1200, width_m: 600, goal: G_east}
  - {id: U1, entrance_m: [4500.0, -900.0], heading_deg: -90, length_m: 1400, width_m: 600, next: U2}
  - {id: U2, entrance_m: [4500.0, -2900.0], heading_deg: -90, length_m: 1400, width_m: 600, next: U3}
  - {id: U3, entrance_m: [4500.0, -4900.0], heading_deg: -90, length_m: 1200, width_m: 600, goal: G_south}
  - {id: D1, entrance_m: [8700.0, 900.0], heading_deg: 90, length_m: 1400, width_m: 600, next: D2}
  - {id: D2, entrance_m: [8700.0, 2900.0], heading_deg: 90, length_m: 1400, width_m: 600, next: D3}
  - {id: D3, entrance_m: [8700.0, 4900.0], heading_deg: 90, length_m: 1200, width_m: 600, goal: G_north}
goals:
  - {id: G_east, position_m: [12300.0, 0.0], metering_interval_s: 6}
  - {id: G_south, position_m: [4500.0, -7000.0], metering_interval_s: 6}
  - {id: G_north, position_m: [8700.0, 7000.0], metering_interval_s: 6}
inflows:
  - {id: west, corridor: W1, rate_per_hour: 60}
  - {id: south, corridor: S1, rate_per_hour: 60}
  - {id: north, corridor: N1, rate_per_hour: 60}
episode:
  aircraft: 60
  episode_s: 3600
  max_flight_s: 1800
