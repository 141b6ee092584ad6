# Ablation of ws-sequencer-gap.yaml: the scripted controller as the teacher.
base: ws-sequencer-gap.yaml
warm_start: {teacher: scripted}
