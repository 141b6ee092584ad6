# ws-sequencer.yaml with the gap reward terms (gate segments, headway, leader speed).
base: ws-sequencer.yaml
env:
  reward: {gate_segments: true, headway: 0.3, headway_s: 2.0, leader_speed: 0.1}
