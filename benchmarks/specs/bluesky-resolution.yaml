# Deconfliction in BlueSky, on the same traffic and seeds: the shipped specialists with BlueSky's own RESO MVP
# (our layers off), with our mvp layer (BlueSky's resolution off), and with neither.
name: BlueSky's MVP against the mvp layer
policies:
  learned: {model: "../../models/{scenario}.zip"}
scenarios: [single, consecutive, split]
agents: [5, 10]
seeds: [0]
episodes: 20
settings: [own]
deconfliction: [none, mvp]
worlds: [bluesky, bluesky-mvp]
tables: [layers]
