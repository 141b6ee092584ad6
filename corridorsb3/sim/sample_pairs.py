"""The neighbour search over recorded samples (the metrics, the plots): the pairs of aircraft of one sample within a
radius, and each aircraft's nearest, exact and not all-pairs (:mod:`corridorsb3.sim.neighbours`' k-d tree). All
distances are in m."""

from __future__ import annotations

import numpy as np

from .neighbours import TreeIndex, close_pairs, knn_rows

# Points per tree when searching recorded samples (sample_pairs, nearest_distance): a few samples at a time.
_TREE_POINTS = 2048


def sample_pairs(pos: np.ndarray, active: np.ndarray, radius_m: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every pair ``i < j`` of aircraft of the same sample, both active, whose distance
    ``np.hypot(x_j - x_i, y_j - y_i)`` is at most ``radius_m`` (inclusive): the finite entries of
    :func:`~corridorsb3.sim.geometry.pairwise`'s upper triangle that are ``<= radius_m``, the same bits, without
    building it.

    :param pos: ``(S, N, 2)`` m (an inactive aircraft's position is not read); ``active`` ``(S, N)`` bool.
    :return: ``sample``, ``i``, ``j`` (int) and ``dist`` (m), each ``(P,)``, sorted by ``(sample, i, j)``: the order
        of ``np.triu_indices`` flattened sample by sample.
    """
    s, n = active.shape
    out: list[list[np.ndarray]] = [[], [], [], []]
    for lo in range(0, s, _chunk(n)):
        a = active[lo:lo + _chunk(n)]
        c = a.shape[0]
        flat = np.where(a[..., None], pos[lo:lo + c], 0.0).reshape(c * n, 2)
        i, j = close_pairs(flat, a.reshape(-1), c, radius_m)
        d = np.hypot(flat[j, 0] - flat[i, 0], flat[j, 1] - flat[i, 1])
        keep = d <= radius_m
        i, j, d = i[keep], j[keep], d[keep]
        o = np.lexsort((j, i))      # rows are sample-major, so (i, j) of flat rows is (sample, i, j)
        i, j, d = i[o], j[o], d[o]
        for bucket, part in zip(out, (lo + i // n, i % n, j % n, d)):
            bucket.append(part)
    if not out[0]:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0)
    return tuple(np.concatenate(b) for b in out)


def _chunk(n: int) -> int:
    """Samples of ``n`` aircraft searched in one tree: about :data:`_TREE_POINTS` points (a tree of every sample
    at once is slower, its points spread over more memory than the caches hold)."""
    return max(1, _TREE_POINTS // max(n, 1))


def nearest_distance(pos: np.ndarray, active: np.ndarray) -> np.ndarray:
    """``(S, N)``: each active aircraft's distance (m) to the nearest other active aircraft of its sample, exactly
    ``pairwise(pos, active)[2].min(axis=-1)`` (:func:`~corridorsb3.sim.geometry.pairwise`); ``inf`` where there is
    none, and for an inactive aircraft.

    :param pos: ``(S, N, 2)`` m (an inactive aircraft's position is not read); ``active`` ``(S, N)`` bool.
    """
    s, n = active.shape
    out = np.full((s, n), np.inf)
    for lo in range(0, s, _chunk(n)):
        a = active[lo:lo + _chunk(n)]
        c = a.shape[0]
        mask = a.reshape(-1)
        flat = np.where(a[..., None], pos[lo:lo + c], 0.0).reshape(c * n, 2)
        rows = np.flatnonzero(mask)
        if rows.size:
            part = np.full(c * n, np.inf)
            part[rows] = knn_rows(TreeIndex(flat, mask, c), rows, 1)[1][:, 0]
            out[lo:lo + c] = part.reshape(c, n)
    return out
