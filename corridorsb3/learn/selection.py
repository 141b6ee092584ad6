"""Model selection on validation episodes that no reported evaluation uses (``corridorsb3 select``).

Validation episodes come from their own seed stream (:data:`~corridorsb3.analysis.evaluation.VALIDATION_STREAM`),
disjoint both from the stream on which training keeps ``.best.zip`` and from the ``corridorsb3 eval --seed S`` stream.
A specialist scores the paper's Table 1 cells (C, S, T, Δd, I at 3, 5 and 10 aircraft) it meets on its scenario,
ties to the larger S + C - I (:func:`~corridorsb3.analysis.paper.selection_key`). A generalist (a model of
``random``) scores the cells of single, consecutive and split (45), ties to its S at 5 plus its S at 10 on the
validation draws of its own random networks (drawn networks only, even where it mixed the paper's layouts in), then
to the scenarios' S + C - I.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Sequence

if TYPE_CHECKING:
    from ..envs.spec import EnvSpec
    from .card import ModelCard

#: The fleet sizes of Table 1.
SIZES = (3, 5, 10)
#: The scenarios a generalist is judged on.
PAPER_SCENARIOS = ("single", "consecutive", "split")


@dataclass(frozen=True)
class Candidate:
    """One candidate's validation score; larger :attr:`key` is better.

    :param path: the zip.
    :param cells: Table 1 cells met (of 15 per scenario).
    :param key: what orders candidates: ``(cells, tie-breaks...)``.
    :param lines: a line per scenario and size, for the report.
    """

    path: str
    cells: int
    key: tuple[float, ...]
    lines: list[str] = field(default_factory=list)


def flown_env(card: ModelCard, scenario: str, setting: str | None = None) -> EnvSpec:
    """The env settings a candidate flies on ``scenario``: its own, or ``setting`` on top (it replaces the aircraft,
    metering and spawn, as ``corridorsb3 eval --setting`` does)."""
    from .modelio import model_env

    return model_env(card, scenario).with_overrides({"setting": setting} if setting else None)


def cells_on(policy, card: ModelCard, scenario: str, episodes: int,
             setting: str | None = None) -> tuple[int, float, list[str]]:
    """Table 1 cells met on ``scenario``'s validation episodes at 3, 5 and 10 aircraft, the tie-break (S + C - I
    summed) and a line per size."""
    from ..analysis.evaluation import VALIDATION_STREAM, SB3Policy, run_episodes
    from ..analysis.metrics import compute_metrics
    from ..analysis.paper import selection_key

    rows, lines = {}, []
    for n in SIZES:
        m = compute_metrics(run_episodes(SB3Policy(policy), scenario, n, episodes, seed=0,
                                         env=flown_env(card, scenario, setting), stream=VALIDATION_STREAM))
        rows[n] = m.to_dict()
        lines.append(f"{scenario} N={n}: C {m.conformance_pct:.1f} S {m.success_pct:.1f} T {m.completion_s:.1f} "
                     f"dd {m.delta_d_episode_median_m:.0f} (pooled {m.delta_d_mean_m:.0f}) I {m.intervention_pct:.1f}")
    met, tie = selection_key(scenario, rows)
    return met, tie, lines


def score_specialist(path: str | os.PathLike, scenario: str, episodes: int, setting: str | None = None) -> Candidate:
    """:raises ~corridorsb3.learn.modelio.ModelFileError: a zip that cannot be loaded."""
    from .modelio import load_policy

    policy, card = load_policy(path)
    met, tie, lines = cells_on(policy, card, scenario, episodes, setting)
    return Candidate(str(path), met, (met, tie), lines)


def score_generalist(path: str | os.PathLike, episodes: int, setting: str | None = None) -> Candidate:
    """:raises ~corridorsb3.learn.modelio.ModelFileError: a zip that cannot be loaded."""
    from ..analysis.evaluation import VALIDATION_STREAM, SB3Policy, run_episodes
    from ..analysis.metrics import compute_metrics
    from .modelio import load_policy

    policy, card = load_policy(path)
    if card.scenario != "random":
        raise ValueError(f"{path} was trained on {card.scenario!r}, not random networks: a generalist's rule "
                         "needs its random networks (select it with --scenario of its own)")
    met, tie, lines = 0, 0.0, []
    for scenario in PAPER_SCENARIOS:
        m, t, own = cells_on(policy, card, scenario, episodes, setting)
        met, tie = met + m, tie + t
        lines += own
    env = flown_env(card, card.scenario, setting)
    if "layouts" in env.scenario_params:   # drawn networks only
        env = env.with_params({**env.scenario_params, "layouts": {}})
    s_random = 0.0
    for n in (5, 10):
        r = compute_metrics(run_episodes(SB3Policy(policy), card.scenario, n, episodes, seed=0, env=env,
                                         stream=VALIDATION_STREAM))
        s_random += r.success_pct
        lines.append(f"{card.scenario} N={n}: S {r.success_pct:.1f} C {r.conformance_pct:.1f} "
                     f"I {r.intervention_pct:.1f}")
    return Candidate(str(path), met, (met, s_random, tie), lines)


def select(candidates: Sequence[str | os.PathLike], scenario: str, episodes: int = 60, setting: str | None = None,
           report: Callable[[str], None] = print) -> Candidate:
    """The best of ``candidates`` on ``scenario``'s validation episodes (``random``: the generalist's rule), each
    reported as it is scored; ties go to the earlier candidate (a shipped model listed first stays)."""
    import torch as th

    th.set_num_threads(1)
    best = None
    for path in candidates:
        c = (score_generalist(path, episodes, setting) if scenario == "random"
             else score_specialist(path, scenario, episodes, setting))
        total = 15 * (len(PAPER_SCENARIOS) if scenario == "random" else 1)
        report(f"{c.path}: {c.cells}/{total} cells, key {', '.join(f'{v:.1f}' for v in c.key[1:])}\n  "
               + "\n  ".join(c.lines))
        if best is None or c.key > best.key:
            best = c
    return best
