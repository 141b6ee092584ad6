# The shipped specialists under each tactical layer, setting paper, seed 0.
name: Tactical deconfliction, setting paper
policies:
  learned: {model: "../../models/{scenario}.zip"}
scenarios: [single, consecutive, split]
agents: [3, 5, 10]
seeds: [0]
episodes: 100
settings: [paper]
deconfliction: [none, mvp, cbf]
tables: [layers]
