"""Each difference of the authors' setting, flown alone and together by the two baseline controllers.

    python scripts/setting_effects.py [--episodes 100] [--seed 0] [--out models/results/settings]

Under the authors' aircraft (five times the text's turn rate and accelerations), four variants:
``aircraft`` (the paper's 6 s metering and the package's spawn), ``+ no metering`` (``metering_per_min: 0``),
``+ their spawn`` (``spawn: authors``), ``setting authors-code`` (both), and that setting with their goal
threshold (``goal_radius_m: 350``, which the setting leaves at the package's 200 m). Each of the scripted controller and the
sequencer flies each variant on single, consecutive and split at 3, 5 and 10 aircraft; the table gives the
paper's Table 1 cells met (``corridorsb3.analysis.paper.cells_met``, out of 45) and T per row. The rows are
written to OUT/{controller}_{variant}.json (as ``eval --json`` rows).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

VARIANTS = {
    "aircraft": {"aircraft": "authors-code"},
    "no-metering": {"aircraft": "authors-code", "metering_per_min": 0.0},
    "their-spawn": {"aircraft": "authors-code", "spawn": "authors"},
    "setting": {"setting": "authors-code"},
    # Not in the setting: their done() threshold, DISTANCE_TO_GOAL_THRESHOLD 0.35 km, against our 200 m.
    "setting+goal-350": {"setting": "authors-code", "goal_radius_m": 350.0},
}
SCENARIOS = ("single", "consecutive", "split")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="models/results/settings")
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    args = parser.parse_args()
    from corridorsb3 import make_env
    from corridorsb3.analysis.evaluation import evaluate_rows
    from corridorsb3.analysis.paper import cells_met
    from corridorsb3.control import make_controller
    from corridorsb3.fileio import atomic_path

    from corridorsb3.analysis.paper import table1

    paper = table1()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = []
    for ctrl in ("scripted", "sequencer"):
        for variant, env in ((v, VARIANTS[v]) for v in args.variants):
            rows = []
            for scenario in SCENARIOS:
                probe = make_env(scenario, **env)
                policy = make_controller(ctrl, probe.config, probe.obs_layout)
                got, _ = evaluate_rows(policy, scenario, [3, 5, 10], args.episodes, seed=args.seed, env_kwargs=env)
                rows += got
            with atomic_path(out / f"{ctrl}_{variant}.json", suffix=".json") as tmp:
                tmp.write_text(json.dumps({"controller": ctrl, "variant": variant, "env": env, "rows": rows},
                                          indent=2) + "\n")
            met = sum(sum(cells_met(r, paper[(r["scenario"], r["agents"])]).values()) for r in rows)
            t = ", ".join(f"{r['completion_s']:.1f}" for r in rows)
            table.append(f"| {ctrl} | {variant} | {met} | {t} |")
            print(table[-1], flush=True)
    print("\n| controller | variant | cells of 45 | T s: single/3, 5, 10, consecutive/3, 5, 10, split/3, 5, 10 |")
    print("| --- | --- | --- | --- |")
    print("\n".join(table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
