# single, setting authors-code (their aircraft, no metering, their spawn).
base: warm-start-cells.yaml
env: {setting: authors-code}
