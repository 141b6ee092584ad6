"""Pick among candidate model zips on validation episodes that the reported evaluation never uses.

    python scripts/select_model.py SCENARIO CANDIDATE.zip [CANDIDATE.zip ...] [--episodes 60]

Validation episodes come from their own seed stream (corridorsb3.analysis.evaluation.VALIDATION_STREAM), disjoint both
from the stream on which training keeps `.best.zip` (TRAINING_EVAL_STREAM) and from the `corridorsb3 eval --seed S`
stream. Each candidate flies with its own environment settings (its aircraft preset among them), or all in the
setting named by `--setting` (a slot's setting: `models/authors-code/` is flown in `authors-code`). A candidate scores the number of the paper's Table 1 cells
(C, S, T, Δd, I at 3, 5 and 10 aircraft) it meets, by corridorsb3.analysis.paper.selection_key (Δd: the per-episode median);
ties go to the larger S + C - I summed over the rows.
"""

from __future__ import annotations

import argparse
import sys


def flown_kwargs(meta: dict, scenario: str, setting: str | None = None) -> dict:
    """The env settings a candidate flies: its own, or ``setting`` on top, as ``corridorsb3 eval --setting`` does
    (it replaces the aircraft, metering and spawn)."""
    from corridorsb3.cli import _apply_flags
    from corridorsb3.learn.modelio import model_env_kwargs

    return _apply_flags(model_env_kwargs(meta, scenario), {"setting": setting} if setting else {})


def validation_score(policy, meta: dict, scenario: str, episodes: int,
                     setting: str | None = None) -> tuple[int, float, list[str]]:
    """Table 1 cells met on ``scenario``'s validation episodes at 3, 5 and 10 aircraft, the tie-break (S + C - I
    summed) and a line per size; the candidate flies its own settings, or ``setting``."""
    from corridorsb3.analysis.evaluation import VALIDATION_STREAM, SB3Policy, run_episodes
    from corridorsb3.analysis.metrics import compute_metrics
    from corridorsb3.analysis.paper import selection_key

    rows, cells = {}, []
    for n in (3, 5, 10):
        m = compute_metrics(run_episodes(SB3Policy(policy), scenario, n, episodes, seed=0,
                                         env_kwargs=flown_kwargs(meta, scenario, setting), stream=VALIDATION_STREAM))
        rows[n] = m.to_dict()
        cells.append(f"N={n}: C {m.conformance_pct:.1f} S {m.success_pct:.1f} T {m.completion_s:.1f} "
                     f"dd {m.delta_d_episode_median_m:.0f} (pooled {m.delta_d_mean_m:.0f}) "
                     f"I {m.intervention_pct:.1f}")
    met, tie = selection_key(scenario, rows)
    return met, tie, cells


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("candidates", nargs="+")
    parser.add_argument("--episodes", type=int, default=60)
    parser.add_argument("--setting", choices=("paper", "authors-code"), default=None,
                        help="fly every candidate in this setting (default: each in its own)")
    args = parser.parse_args()
    import torch as th

    from corridorsb3.cli import setting_label
    from corridorsb3.learn.modelio import ModelFileError, load_policy

    th.set_num_threads(1)
    best = None
    for path in args.candidates:
        try:
            policy, meta = load_policy(path)
        except ModelFileError as exc:
            print(f"select_model.py: error: {exc}", file=sys.stderr)
            return 2
        met, tie, cells = validation_score(policy, meta, args.scenario, args.episodes, args.setting)
        flown = setting_label(flown_kwargs(meta, args.scenario, args.setting), args.scenario)
        print(f"{path} ({flown}): {met}/15 cells, tie-break {tie:.1f}; " + "; ".join(cells))
        if best is None or (met, tie) > best[0]:
            best = ((met, tie), path)
    print(f"selected {best[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
