"""Pick the generalist (#32) among candidate zips on validation episodes only: the paper's three scenarios and
random networks, none of them the held-out suite.

    python scripts/select_general.py CANDIDATE.zip [CANDIDATE.zip ...] [--episodes 60]

A candidate scores the Table 1 cells it meets on the validation episodes of single, consecutive and split (45 in
all, scripts/select_model.py's rule for each), in its own setting; ties go to its S at 5 plus its S at 10 on the
validation episodes of its random networks (`--scenario random` with its recorded generator, drawn networks only
even where a stage mixed the paper's layouts in: draws of the validation stream's seeds, disjoint from the
held-out files), then to the scenarios' S + C - I.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("candidates", nargs="+")
    parser.add_argument("--episodes", type=int, default=60)
    args = parser.parse_args()
    import torch as th

    from corridorsb3.analysis.evaluation import VALIDATION_STREAM, SB3Policy, run_episodes
    from corridorsb3.analysis.metrics import compute_metrics
    from corridorsb3.learn.modelio import ModelFileError, load_policy, model_env_kwargs
    from select_model import validation_score

    th.set_num_threads(1)
    best = None
    for path in args.candidates:
        try:
            policy, meta = load_policy(path)
        except ModelFileError as exc:
            print(f"select_general.py: error: {exc}", file=sys.stderr)
            return 2
        met, tie, lines = 0, 0.0, []
        for scenario in ("single", "consecutive", "split"):
            m, t, cells = validation_score(policy, meta, scenario, args.episodes)
            met, tie = met + m, tie + t
            lines.append(f"{scenario} {m}/15 ({'; '.join(cells)})")
        s_random = 0.0
        kwargs = model_env_kwargs(meta)
        if "layouts" in kwargs.get("scenario_params", {}):
            # Drawn networks only: a stage that mixed the paper's layouts in would otherwise fly them here too.
            kwargs["scenario_params"] = {**kwargs["scenario_params"], "layouts": {}}
        for n in (5, 10):
            r = compute_metrics(run_episodes(SB3Policy(policy), meta["scenario"], n, args.episodes, seed=0,
                                             env_kwargs=kwargs, stream=VALIDATION_STREAM))
            s_random += r.success_pct
            lines.append(f"{meta['scenario']} N={n}: S {r.success_pct:.1f} C {r.conformance_pct:.1f} "
                         f"I {r.intervention_pct:.1f}")
        print(f"{path}: {met}/45 cells, random S5 + S10 {s_random:.1f}, tie-break {tie:.1f}\n  " + "\n  ".join(lines),
              flush=True)
        if best is None or (met, s_random, tie) > best[0]:
            best = ((met, s_random, tie), path)
    print(f"selected {best[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
