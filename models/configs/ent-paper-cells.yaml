# ws-local-gap-separate-cells.yaml with an entropy bonus, which holds the action std.
base: ws-local-gap-separate-cells.yaml
ent_coef: 0.005
