# The generalists on Table 1's scenarios, each in its own setting, seeds 0-2.
name: Table 1, the generalists
policies:
  general: {model: "../../models/general.zip"}
  general-authors-code: {model: "../../models/authors-code/general.zip"}
scenarios: [single, consecutive, split]
agents: [3, 5, 10]
seeds: [0, 1, 2]
episodes: 100
settings: [own]
tables: [paper, intervals]
