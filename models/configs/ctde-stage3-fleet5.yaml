# The v-models' third stage: fleet5-stage2.yaml.
base: fleet5-stage2.yaml
