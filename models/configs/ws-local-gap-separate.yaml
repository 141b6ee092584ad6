# ws-local-gap.yaml with the critic on a features extractor of its own, so that the value loss cannot move the actor
# outside PPO's clip (docs/stack-pitfalls.md), and the periodic evaluation on the sizes a model is judged on.
base: ws-local-gap.yaml
eval_agents: [3, 5, 10]
eval_freq: 500000
policy_kwargs: {critic: separate}
