# The example network: its own model, the specialists zero-shot and the controllers, with and without cbf.
name: The example network (two-inflows)
policies:
  network: {model: "../../models/networks/{scenario}.zip"}
  single: {model: "../../models/single.zip"}
  consecutive: {model: "../../models/consecutive.zip"}
  split: {model: "../../models/split.zip"}
  scripted: {controller: scripted}
  sequencer: {controller: sequencer}
scenarios: ["../../scenarios/networks/two-inflows.yaml"]
agents: [10, 20, 40]
seeds: [0]
episodes: 50
settings: [own]
deconfliction: [none, cbf]
tables: [rows]
