# ws-local-gap-authors-separate-judged.yaml with .best kept on the Table 1 cells of the periodic evaluation.
base: ws-local-gap-authors-separate-judged.yaml
eval_score: paper-cells
