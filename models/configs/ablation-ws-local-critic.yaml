# Ablation of ws-sequencer-gap.yaml: the local critic, which is ws-local-gap.yaml itself.
base: ws-local-gap.yaml
