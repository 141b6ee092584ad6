# ws-local-gap-authors.yaml with the critic on a features extractor of its own.
base: ws-local-gap-authors.yaml
policy_kwargs: {critic: separate}
