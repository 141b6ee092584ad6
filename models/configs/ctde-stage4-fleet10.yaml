# The v-models' fourth stage: mixed-stage.yaml.
base: mixed-stage.yaml
