# Ablation of ctde-curriculum.yaml: no sequencing features in the observation.
base: ctde-curriculum.yaml
env:
  observation: {sequencing: false}
