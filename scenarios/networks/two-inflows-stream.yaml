# The example network (two-inflows.yaml) under a stream: each inflow requests 60 aircraft an hour (docs/networks.md).
#
#   west inflow -> W1 --\                  /-> B (north) -> G_north (4 s metering)
#                        >-> M1 (NE) -----<
#   south inflow -> S1 -/  (70 %)          \-> A (SE) --\
#                   S1 ---(30 %)--> C (east) ------------>-> M2 (east) -> G_east (6 s metering)
format: 1
name: two-inflows-stream
corridors:
  - {id: W1, entrance_m: [-3000, 0], heading_deg: 0, length_m: 1600, width_m: 600, next: M1}
  - {id: S1, entrance_m: [0, -3000], heading_deg: 90, length_m: 1600, width_m: 600, next: {M1: 0.7, C: 0.3}}
  - {id: M1, entrance_m: [0, 0], heading_deg: 45, length_m: 1600, width_m: 600, next: {A: 0.5, B: 0.5}}
  - {id: B, entrance_m: [1500, 1900], heading_deg: 90, length_m: 1200, width_m: 600, goal: G_north}
  - {id: A, entrance_m: [2400, 1100], heading_deg: -45, length_m: 1600, width_m: 600, next: M2}
  - {id: C, entrance_m: [1000, -900], heading_deg: 0, length_m: 1600, width_m: 600, next: M2}
  - {id: M2, entrance_m: [4500, -500], heading_deg: 0, length_m: 1600, width_m: 600, goal: G_east}
goals:
  - {id: G_east, position_m: [7100, -500], metering_interval_s: 6}
  - {id: G_north, position_m: [1500, 4100], metering_interval_s: 4}
inflows:
  - {id: west, corridor: W1, rate_per_hour: 60, spawn: {gap_m: 400, depth_m: 1800, width_m: 3000}}
  - {id: south, corridor: S1, rate_per_hour: 60, spawn: {gap_m: 400, depth_m: 1800, width_m: 3000}}
episode:
  aircraft: 20             # slots: the most aircraft aloft at once
  episode_s: 3600          # one hour
  max_flight_s: 900        # an aircraft aloft 15 min is removed (counted as removed_timeout)
