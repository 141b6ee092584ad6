# The v-models' first stage: PPO from scratch with the centralised critic, 3 aircraft, the packaged reward.
policy_kwargs: {critic: central}
