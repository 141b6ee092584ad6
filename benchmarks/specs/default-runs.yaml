# What `corridorsb3 train --scenario S --max-minutes 30` gives: the zip each such run wrote, on a seed that no
# selection used (seed 5), 100 episodes at 3, 5 and 10 aircraft.
name: 30-minute default runs
policies:
  default-30min: {model: "../../models/results/default-runs/{scenario}-30min.zip"}
scenarios: [single, consecutive]
agents: [3, 5, 10]
seeds: [5]
episodes: 100
settings: [paper]
tables: [paper]
