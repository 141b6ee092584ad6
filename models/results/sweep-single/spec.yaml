# `corridorsb3 sweep models/configs/sweep-single-seeds.yaml --out runs/sweep-single`: the packaged `single`
# configuration trained with three seeds at a budget of 1M agent-steps each, then evaluated like
# `corridorsb3 eval --agents 3 5 10 --episodes 100 --seed 0`.
grid:
  scenario: [single]
  seed: [0, 1, 2]
fixed:
  total_timesteps: 1000000
eval:
  agents: [3, 5, 10]
  episodes: 100
  seed: 0
