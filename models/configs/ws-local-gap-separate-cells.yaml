# ws-local-gap-separate.yaml with .best kept on the Table 1 cells of the periodic evaluation (then S + C - I).
base: ws-local-gap-separate.yaml
eval_score: paper-cells
