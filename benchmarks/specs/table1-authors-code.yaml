# Table 1 in setting authors-code (the like-for-like block): models/authors-code/, the controllers, seeds 0-2.
name: Table 1, setting authors-code
policies:
  learned: {model: "../../models/authors-code/{scenario}.zip"}
  scripted: {controller: scripted}
  sequencer: {controller: sequencer}
scenarios: [single, consecutive, split]
agents: [3, 5, 10]
seeds: [0, 1, 2]
episodes: 100
settings: [authors-code]
tables: [paper, intervals]
detail: [learned]
