# Ablation of ws-sequencer-gap.yaml without its gap reward terms: ws-sequencer.yaml itself.
base: ws-sequencer.yaml
