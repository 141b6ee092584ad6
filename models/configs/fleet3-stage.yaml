# A 3-aircraft stage, resumed from a denser stage with --resume: back to the paper's training density, so that
# the policy regains the 3-aircraft skills after learning denser traffic. The reward comes from the resumed stage.
n_agents: 3
