# The city model (models/city.zip, #49: observation layout 3, trained with mixed aircraft types on random networks
# with city-scale draws, fleets to 40) on the held-out city suite, the held-out suite and the paper's three layouts,
# beside the shipped generalist, both in the paper setting (the city model trained with light aircraft mixed in).
name: The city model
policies:
  city: {model: "../../models/city.zip"}
  general: {model: "../../models/general.zip"}
scenarios: ["../../scenarios/networks/held-out/city/*.yaml"]
agents: [20, 40]
seeds: [0]
episodes: 20
settings: [paper]
tables: [matrix, rows]
