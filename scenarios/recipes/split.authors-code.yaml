# split, setting authors-code.
base: warm-start-cells.yaml
env: {setting: authors-code}
