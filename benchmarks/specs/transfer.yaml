# Transfer to layouts no model trained on: the held-out suite and the paper's three, the generalist, the
# specialists, the example network's model, the sequencer and the scripted controller, each in its own setting.
name: Transfer to the held-out suite
policies:
  general: {model: "../../models/general.zip"}
  single: {model: "../../models/single.zip"}
  consecutive: {model: "../../models/consecutive.zip"}
  split: {model: "../../models/split.zip"}
  two-inflows: {model: "../../models/networks/two-inflows.zip"}
  sequencer: {controller: sequencer}
  scripted: {controller: scripted}
scenarios: ["../../scenarios/networks/held-out/*.yaml", "../../scenarios/networks/held-out/drawn/*.yaml",
            single, consecutive, split]
agents: [5, 10]
seeds: [0]
episodes: 100
settings: [own]
tables: [matrix]
