# What `corridorsb3 train --scenario S --max-minutes 30` gives with the default recipe, on a seed that no selection
# used (seed 5), 100 episodes at 3, 5 and 10 aircraft: the zip each run wrote. single and split ran that command
# (split reached its 6M agent-steps at 29.8 minutes); consecutive's ran the same resolved configuration as
# `corridorsb3 train --scenario consecutive --seed 0 --recipe runs/fast.yaml --timesteps 6000000 --compile
# --max-minutes 30` with runs/fast.yaml `{base: models/configs/ent-paper-cells.yaml, warm_start:
# {imitation_decay_steps: 1000000}}`, before scenarios/recipes/consecutive.yaml was that recipe.
name: 30-minute default runs
policies:
  default-30min: {model: "../runs/{scenario}-30min.zip"}
scenarios: [single, consecutive, split]
agents: [3, 5, 10]
seeds: [5]
episodes: 100
settings: [paper]
tables: [paper]
