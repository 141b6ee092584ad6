# general.yaml with the critic on a features extractor of its own.
base: general.yaml
policy_kwargs: {critic: separate}
