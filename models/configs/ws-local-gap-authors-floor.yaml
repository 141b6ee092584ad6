# ws-local-gap-authors.yaml with the imitation term kept at 0.1 after its decay.
base: ws-local-gap-authors.yaml
warm_start: {imitation_final_weight: 0.1}
