# Table 1 in setting paper: the shipped specialists, the scripted controller and the sequencer, seeds 0-2.
name: Table 1, setting paper
policies:
  learned: {model: "../../models/{scenario}.zip"}
  scripted: {controller: scripted}
  sequencer: {controller: sequencer}
scenarios: [single, consecutive, split]
agents: [3, 5, 10]
seeds: [0, 1, 2]
episodes: 100
settings: [paper]
tables: [paper, intervals]
detail: [learned]
paired: [learned, sequencer]
