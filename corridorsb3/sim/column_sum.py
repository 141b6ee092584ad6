"""Sums over an aircraft's few neighbours with the bits of numpy's sum over all the columns of its dense row: what
keeps the deconfliction layers' sums unchanged when they run over the node slots instead of every aircraft."""

from __future__ import annotations

import functools

import numpy as np

# numpy's float64 sum along a contiguous row of n values (numpy/_core/src/umath/loops_utils.h.src, pairwise_sum):
# below 8 values, one after the other; up to 128, eight interleaved accumulators (column c adds into lane c % 8,
# up to the last multiple of 8), combined as ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7)), then the rest one
# after the other; beyond 128, the two halves (the first a multiple of 8 long) summed so and added; and the
# reduction starts from the identity, 0. Zeros change no partial sum, so the sum of a row that is zero but for a
# few columns follows from those columns alone.
_BLOCK = 128


@functools.lru_cache(maxsize=64)
def _sum_plan(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[tuple[int, int], ...]]:
    """numpy's summation tree over ``n`` columns: its leaf blocks' first columns ``(L,)``, lengths ``(L,)`` and
    lane spans (the columns summed in lanes, from each block's first; 0 below 8 columns), and the additions that
    combine the leaves, in order: ``(a, b)`` adds value ``b`` into ``a`` (values are the leaves, numbered in
    order)."""
    starts, lengths, adds = [], [], []

    def walk(lo: int, m: int) -> int:
        if m <= _BLOCK:
            starts.append(lo)
            lengths.append(m)
            return len(starts) - 1
        half = m // 2
        half -= half % 8
        left = walk(lo, half)
        right = walk(lo + half, m - half)
        adds.append((left, right))
        return left

    walk(0, n)
    lengths_a = np.array(lengths)
    lanes = np.where(lengths_a >= 8, lengths_a - lengths_a % 8, 0)
    return np.array(starts), lengths_a, lanes, tuple(adds)


def column_sum(values: np.ndarray, cols: np.ndarray, n: int) -> np.ndarray:
    """``(R,)`` exactly ``dense.sum(axis=1)`` of the ``(R, n)`` rows that hold ``values`` ``(R, S)`` at columns
    ``cols`` ``(R, S)`` (distinct per row; a column ``>= n`` is dropped) and zeros elsewhere, in ``O(R S)``: the
    order in which numpy adds a row's columns, applied to the few that are not zero (the sign of a zero sum aside).
    ``tests/sim/test_neighbours.py`` checks it against numpy's own sum."""
    r, s = values.shape
    starts, lengths, lanes, adds = _sum_plan(n)
    o = np.argsort(cols, axis=1, kind="stable")                  # each row's columns in ascending order
    cols = np.take_along_axis(cols, o, axis=1)
    values = np.where(cols < n, np.take_along_axis(values, o, axis=1), 0.0)
    cols = np.minimum(cols, n - 1)
    leaf = np.searchsorted(starts, cols, side="right") - 1       # (R, S)
    off = cols - starts[leaf]
    in_lane = off < lanes[leaf]
    rows = np.arange(r)
    acc = np.zeros((r, len(starts), 8))
    for k in range(s):                                           # column order: each lane adds in order
        hit = in_lane[:, k]
        acc[rows[hit], leaf[hit, k], off[hit, k] % 8] += values[hit, k]
    total = ((acc[..., 0] + acc[..., 1]) + (acc[..., 2] + acc[..., 3])) + ((acc[..., 4] + acc[..., 5])
                                                                           + (acc[..., 6] + acc[..., 7]))
    for k in range(s):                                           # the rest of each block, one after the other
        hit = ~in_lane[:, k]
        total[rows[hit], leaf[hit, k]] += values[hit, k]
    for a, b in adds:
        total[:, a] = total[:, a] + total[:, b]
    return 0.0 + total[:, 0]
