# ws-local-gap-authors-separate-cells.yaml with an entropy bonus.
base: ws-local-gap-authors-separate-cells.yaml
ent_coef: 0.005
