# consecutive, setting paper: the warm start with an entropy bonus, which holds the action std near 0.4 where
# without it the std decays to 0.1 and T stays on a plateau.
base: warm-start-cells.yaml
ent_coef: 0.005
