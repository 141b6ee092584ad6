"""The paper's bar: which cells of one evaluation row meet Table 1 (Aloor & Balakrishnan).

One rule, used by ``scripts/compare_paper.py`` (the README's table) and ``scripts/select_model.py`` (model
choice): C and S at least the paper's; T, Δd and I at most. The paper's Δd cell is compared with the
per-episode median (``delta_d_episode_median_m``), the form of the authors' evaluation code: the paper's
"0 ± 36" cannot be a mean of positive shortfalls, so it is not the pooled mean over violating pair-steps.
"""

from __future__ import annotations

from typing import Mapping

#: Table 1 column -> (evaluation-row key, True where higher is better).
BAR: dict[str, tuple[str, bool]] = {
    "C": ("conformance_pct", True),
    "S": ("success_pct", True),
    "T": ("completion_s", False),
    "dd_mean": ("delta_d_episode_median_m", False),
    "I": ("intervention_pct", False),
}


def cells_met(row: Mapping[str, float | None], paper_row: Mapping[str, float]) -> dict[str, bool]:
    """Per Table 1 column, whether ``row`` (an ``eval --json`` row or ``Metrics.to_dict()``) meets the paper's
    ``paper_row``; a metric without samples (``None``) does not."""
    out = {}
    for col, (key, higher) in BAR.items():
        v = row.get(key)
        out[col] = v is not None and (v >= paper_row[col] if higher else v <= paper_row[col])
    return out
