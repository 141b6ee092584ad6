# The sim-to-sim check: the shipped specialists (both settings) and the sequencer, flown in BlueSky and in the
# package's engine on the same episodes (the [bluesky] extra; BlueSky at its defaults: the preset's type, the bank
# that gives the preset's turn rate, no resolution of its own).
name: BlueSky against the engine
policies:
  learned: {model: "../../models/{scenario}.zip"}
  learned-authors-code: {model: "../../models/authors-code/{scenario}.zip"}
  sequencer: {controller: sequencer}
scenarios: [single, consecutive, split]
agents: [3, 5, 10]
seeds: [0]
episodes: 20
settings: [own]
worlds: [engine, bluesky]
tables: [gaps]
