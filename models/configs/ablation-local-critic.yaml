# Ablation of ctde-curriculum.yaml: the local critic.
base: ctde-curriculum.yaml
policy_kwargs: {critic: local}
