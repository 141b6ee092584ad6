# warm-start.yaml, with the periodic evaluation (which keeps .best.zip) on the fleet sizes a model is judged on and
# .best kept on the Table 1 cells met there (then S + C - I): the rule validation applies.
base: warm-start.yaml
eval_agents: [3, 5, 10]
eval_freq: 500000
eval_score: paper-cells
