# ws-local-gap-authors.yaml with a trust region: SB3 stops an update's epochs at approx KL > 0.03.
base: ws-local-gap-authors.yaml
target_kl: 0.02
