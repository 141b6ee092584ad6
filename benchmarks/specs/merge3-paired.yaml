# The held-out cell the generalist reads as missed on 100 episodes (merge-3, I at 10 aircraft): 1000 episodes of
# the generalist and the sequencer, and the paired bootstrap of the difference of their I%.
name: merge-3 at 10 aircraft, 1000 paired episodes
policies:
  general: {model: "../../models/general.zip"}
  sequencer: {controller: sequencer}
scenarios: ["../../scenarios/networks/held-out/merge-3.yaml"]
agents: [10]
seeds: [0]
episodes: 1000
settings: [own]
paired: [general, sequencer]
tables: [rows]
