# single, setting paper.
base: warm-start-cells.yaml
