# CorridorTask.SPLIT: the split scenario under the paper's setting (corridorsb3.benchmarl.CorridorTaskConfig).
n_agents: 3
setting: paper
scenario_params: {}
