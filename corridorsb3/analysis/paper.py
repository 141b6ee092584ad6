"""The paper's bar: which cells of one evaluation row meet Table 1 (Aloor & Balakrishnan).

One rule, used by ``corridorsb3 benchmark`` (the README's table) and ``corridorsb3 select`` (model
choice): C and S at least the paper's; T, Δd and I at most. The paper's Δd cell is compared with the
per-episode median (``delta_d_episode_median_m``), the form of the authors' evaluation code: the paper's
"0 ± 36" cannot be a mean of positive shortfalls, so it is not the pooled mean over violating pair-steps.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Mapping

#: Table 1 column -> (evaluation-row key, True where higher is better).
BAR: dict[str, tuple[str, bool]] = {
    "C": ("conformance_pct", True),
    "S": ("success_pct", True),
    "T": ("completion_s", False),
    "dd_mean": ("delta_d_episode_median_m", False),
    "I": ("intervention_pct", False),
}


#: The same bar with S and T read by the authors' runner (:func:`~corridorsb3.analysis.metrics.authors_completion`).
BAR_AUTHORS: dict[str, tuple[str, bool]] = {**BAR, "S": ("success_authors_pct", True),
                                            "T": ("completion_authors_s", False)}
#: The bars by name: ``ours`` (the package's definitions) and ``authors`` (S and T by the authors' runner).
RULES = {"ours": BAR, "authors": BAR_AUTHORS}


@functools.lru_cache(maxsize=1)
def _rows() -> tuple[dict, ...]:
    return tuple(json.loads((Path(__file__).with_name("paper_table1.json")).read_text())["rows"])


def table1() -> dict[tuple[str, int], dict[str, float]]:
    """Table 1 of the paper, ``(scenario, aircraft) -> {"C", "S", "T", "dd_mean", "dd_std", "I"}`` (a fresh copy;
    the file ``paper_table1.json`` beside this module, 100 episodes per row)."""
    return {(r["scenario"], int(r["agents"])): dict(r) for r in _rows()}


def selection_key(scenario: str, rows: Mapping[int, Mapping[str, float | None]]) -> tuple[int, float]:
    """The model-selection rule: ``(cells met, S + C - I)`` summed over ``rows`` (fleet size -> an evaluation
    row), larger is better; ``corridorsb3 select`` and the periodic evaluation's ``paper-cells`` score. A
    metric without samples (``None``: no aircraft entered a corridor, so C and I) adds 0 to the tie-break.

    :raises ValueError: a size without a Table 1 row for ``scenario``.
    """
    table = table1()
    met, tie = 0, 0.0
    for n, row in rows.items():
        if (scenario, int(n)) not in table:
            raise ValueError(f"Table 1 has no row for {scenario!r} at {n} aircraft")
        met += sum(cells_met(row, table[(scenario, int(n))]).values())
        tie += sum(0.0 if row.get(k) is None else float(row[k]) * sign
                   for k, sign in (("success_pct", 1.0), ("conformance_pct", 1.0), ("intervention_pct", -1.0)))
    return met, tie


def cells_met(row: Mapping[str, float | None], paper_row: Mapping[str, float],
              rule: str = "ours") -> dict[str, bool]:
    """Per Table 1 column, whether ``row`` (an ``eval --json`` row or ``Metrics.to_dict()``) meets the paper's
    ``paper_row`` by ``rule`` (:data:`RULES`); a metric without samples (``None``, or absent from an older row)
    does not."""
    if rule not in RULES:
        raise ValueError(f"rule must be one of {', '.join(RULES)}, got {rule!r}")
    out = {}
    for col, (key, higher) in RULES[rule].items():
        v = row.get(key)
        out[col] = v is not None and (v >= paper_row[col] if higher else v <= paper_row[col])
    return out
