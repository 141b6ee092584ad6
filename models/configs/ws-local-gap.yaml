# ws-sequencer-gap.yaml with the local critic (decentralised training and execution).
base: ws-sequencer-gap.yaml
policy_kwargs: {critic: local}
