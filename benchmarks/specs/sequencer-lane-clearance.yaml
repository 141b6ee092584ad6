# Calibration of the sequencer (control/sequencer.py, lane_clearance_m): its default (every aircraft spaces along
# the axis) against aircraft 340 m across the axis not spacing, on eval seed 11. Not in docs/results.md.
name: Sequencer, lane clearance
policies:
  sequencer: {controller: sequencer}
  clearance-340: {controller: sequencer, fields: {lane_clearance_m: 340}}
scenarios: [single, consecutive, split]
agents: [3, 5, 10]
seeds: [11]
episodes: 40
settings: [paper]
tables: [rows]
