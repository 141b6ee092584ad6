# ws-local-gap-authors-separate.yaml with the periodic evaluation on the sizes a model is judged on.
base: ws-local-gap-authors-separate.yaml
eval_agents: [3, 5, 10]
eval_freq: 500000
