"""The README's deconfliction table: each shipped model at 3, 5 and 10 aircraft with each layer.

    python scripts/deconfliction_table.py [--preset paper|authors-code] [--episodes 100] [--seed 0] [--out FILE]

Runs what `corridorsb3 eval --model MODEL --agents 3 5 10 --episodes 100 --seed 0 --deconfliction L` runs, on the
models of one aircraft preset (paper: models/NAME.zip; authors-code: models/authors-code/NAME.zip, each flown with
its own limits), times each (model, layer) evaluation of all three sizes, and prints the table in Markdown. The
default --out is models/results/deconfliction.json (paper) or models/results/authors-code/deconfliction.json.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--preset", choices=["paper", "authors-code"], default="paper")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    sub = "" if args.preset == "paper" else f"{args.preset}/"
    args.out = args.out or str(ROOT / "models" / "results" / f"{sub}deconfliction.json")
    import torch as th

    from corridorsb3.control.deconfliction import LAYERS
    from corridorsb3.analysis.evaluation import SB3Policy, evaluate_rows
    from corridorsb3.fileio import atomic_path
    from corridorsb3.learn.modelio import aircraft_preset_of, load_policy, model_env_kwargs

    th.set_num_threads(1)
    runs = []
    for name in ("single", "consecutive", "split"):
        policy, meta = load_policy(ROOT / "models" / f"{sub}{name}.zip")
        env_kwargs = model_env_kwargs(meta)
        if aircraft_preset_of(env_kwargs) != args.preset:
            print(f"deconfliction_table.py: error: models/{sub}{name}.zip flies aircraft "
                  f"{aircraft_preset_of(env_kwargs)}, not {args.preset}", file=sys.stderr)
            return 2
        for layer in LAYERS:
            start = time.perf_counter()
            rows, _ = evaluate_rows(SB3Policy(policy), name, [3, 5, 10], args.episodes, seed=args.seed,
                                    env_kwargs=env_kwargs, deconfliction=layer)
            runs.append({"model": name, "deconfliction": layer, "eval_s": round(time.perf_counter() - start, 2),
                         "rows": rows})
            print(f"{name} {layer}: {runs[-1]['eval_s']} s", file=sys.stderr, flush=True)
    with atomic_path(args.out, suffix=".json") as tmp:
        tmp.write_text(json.dumps({"episodes": args.episodes, "seed": args.seed, "aircraft": args.preset,
                                   "runs": runs}, indent=2) + "\n")
    print(f"aircraft preset: {args.preset}\n")
    from corridorsb3.analysis.tables import DECONFLICTION_TABLE, columns, markdown_table

    cols = columns(DECONFLICTION_TABLE)
    body = []
    for n in (3, 5, 10):
        for run in runs:
            r = next(x for x in run["rows"] if x["agents"] == n)
            body.append([run["model"], *(c.render(r) for c in cols), f"{run['eval_s']:.1f}"])
    print(markdown_table(body, ["model", *(c.header for c in cols), "eval s (3 sizes)"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
