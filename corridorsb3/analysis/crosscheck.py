"""Checking a run flown in another simulator: the package's separation count against the simulator's own, and
the gap between the two simulators' metrics on the same seeds."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .metrics import pairwise_distances
from .trajectories import Trajectories


def los_pairs(tr: Trajectories) -> np.ndarray:
    """``(E, T+1, N, N)`` bool, symmetric: pairs of active aircraft closer than the separation at each sample, as
    the metrics count them (their upper triangle summed is ``delta_d_count``)."""
    return pairwise_distances(tr) < tr.sep_min_m


def los_agreement(tr: Trajectories) -> dict[str, int | float | None]:
    """The package's loss-of-separation pair-steps against those of the simulator that flew ``tr``
    (:attr:`Trajectories.simulator_los`), pair by pair and sample by sample.

    :return: ``los_pair_steps`` (ours), ``simulator_los_pair_steps``, ``los_only_ours`` and ``los_only_simulator``
        (pair-steps one side counts and the other does not) and ``los_disagreement_margin_m``: the largest
        ``|d - separation|`` of our distance over those pair-steps (``None`` when they agree), which tells a
        threshold case (a difference of the two distance formulas) from a real disagreement.
    :raises ValueError: ``tr`` has no simulator count (it was flown by the package's engine).
    """
    if tr.simulator_los is None:
        raise ValueError("these trajectories carry no simulator loss-of-separation count (flown by the package)")
    n = tr.n_agents
    iu = np.triu_indices(n, k=1)
    dist = pairwise_distances(tr)[:, :, iu[0], iu[1]]
    ours = dist < tr.sep_min_m                      # los_pairs' rule, on the distances already computed
    theirs = np.asarray(tr.simulator_los, dtype=bool)[:, :, iu[0], iu[1]]
    differ = ours != theirs
    margin = np.abs(dist[differ] - tr.sep_min_m)
    margin = margin[np.isfinite(margin)]
    return {
        "los_pair_steps": int(ours.sum()),
        "simulator_los_pair_steps": int(theirs.sum()),
        "los_only_ours": int((ours & ~theirs).sum()),
        "los_only_simulator": int((theirs & ~ours).sum()),
        "los_disagreement_margin_m": float(margin.max()) if margin.size else None,
    }


def gap_rows(flown: Sequence[dict], reference: Sequence[dict], keys: Sequence[str]) -> list[dict]:
    """Per row, ``flown - reference`` for each metric in ``keys`` (``None`` where either is missing); the rows
    are matched by fleet size."""
    by_size = {r["agents"]: r for r in reference}
    out = []
    for row in flown:
        ref = by_size[row["agents"]]
        gap = {"scenario": row["scenario"], "agents": row["agents"], "episodes": row["episodes"]}
        for k in keys:
            a, b = row.get(k), ref.get(k)
            gap[k] = None if a is None or b is None else a - b
        out.append(gap)
    return out
