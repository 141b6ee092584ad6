# #31: ws-local-gap-authors-separate-cells.yaml with an entropy bonus, against the action std's decay to 0.09-0.14
# that left T on a plateau.
base: ws-local-gap-authors-separate-cells.yaml
ent_coef: 0.005
