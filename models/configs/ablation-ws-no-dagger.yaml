# Ablation of ws-sequencer-gap.yaml: cloning alone, on as many teacher states as cloning and DAgger see together.
base: ws-sequencer-gap.yaml
warm_start: {demo_steps: 600000, dagger_rounds: 0}
