# The held-out city suite (#49): four networks of 12-20 corridors that no model trained on, one under a stream of
# 180 aircraft an hour; the shipped generalist against the sequencer and the scripted controller, at 20 and 40
# aircraft (the stream: 20 and 40 slots). Written by benchmarks/city_layouts.py.
name: The held-out city suite
policies:
  general: {model: "../../models/general.zip"}
  sequencer: {controller: sequencer}
  scripted: {controller: scripted}
scenarios: ["../../scenarios/networks/held-out/city/*.yaml"]
agents: [20, 40]
seeds: [0]
episodes: 20
settings: [own]
tables: [matrix, rows]
