# consecutive, setting authors-code.
base: warm-start.yaml
env: {setting: authors-code}
