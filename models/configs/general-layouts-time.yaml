# general-layouts.yaml with a time cost per step for every aircraft still flying.
base: general-layouts.yaml
env:
  reward: {time: 0.05}
