# The city model (models/city.zip, #49: observation layout 3, trained with mixed aircraft types on random networks
# with city-scale draws, fleets to 40) on the held-out city suite, beside the shipped generalist, both in the paper
# setting (the city model trained with light aircraft mixed in). Seed 1: seed 0's episodes chose among the stage's
# checkpoints (models/MANIFEST.json "city").
name: The city model
policies:
  city: {model: "../../models/city.zip"}
  general: {model: "../../models/general.zip"}
scenarios: ["../../scenarios/networks/held-out/city/*.yaml"]
agents: [20, 40]
seeds: [1]
episodes: 20
settings: [paper]
tables: [matrix, rows]
