# general.yaml in setting authors-code.
base: general.yaml
env: {setting: authors-code}
