# ws-local-gap.yaml in setting authors-code.
base: ws-local-gap.yaml
env: {setting: authors-code}
