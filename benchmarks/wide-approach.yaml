# A wide approach for the neighbour-search benchmark (benchmarks/neighbour_search.py): one 3 km wide corridor to one
# unmetered goal, fed by a spawn area of 12 km x 24 km, whose hexagonal lattice at the 300 m separation holds
# about 3,700 aircraft (sim/scenario.py lattice_points), so that episodes of up to 2,000 aircraft spawn at random
# on every seed. The whole area lies within the observation's 20 km of the goal.
format: 1
name: wide-approach
corridors:
  - {id: A, entrance_m: [0, 0], heading_deg: 0, length_m: 1500, width_m: 3000, goal: G}
goals:
  - {id: G, position_m: [1900, 0], metering_interval_s: 0}
inflows:
  - id: wide
    corridor: A
    share: 1.0
    spawn: {gap_m: 400, depth_m: 12200, width_m: 27000}
episode:
  aircraft: 1000
