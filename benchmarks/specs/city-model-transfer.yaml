# The city model (models/city.zip, #49) on the held-out suite and the paper's three layouts at 5 and 10 aircraft,
# beside the shipped generalist, both in the paper setting: what carrying the generalist onto observation layout 3
# and training it at city scale cost or gained on the layouts it was judged on before.
name: The city model on the held-out suite
policies:
  city: {model: "../../models/city.zip"}
  general: {model: "../../models/general.zip"}
scenarios: ["../../scenarios/networks/held-out/*.yaml", "../../scenarios/networks/held-out/drawn/*.yaml",
            single, consecutive, split]
agents: [5, 10]
seeds: [0]
episodes: 100
settings: [paper]
tables: [matrix, rows]
