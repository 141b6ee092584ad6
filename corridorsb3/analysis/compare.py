"""Two controllers flown on the same episodes, compared with a paired bootstrap.

A 100-episode table can show one controller's I% a few tenths of a point above another's when the two do not
differ: the per-episode spread of I% is wide. Resampling the episodes (the same indices for both, since episode
k of one seed starts the same for every controller) gives an interval for the difference that a single table
row does not. The metric itself is :func:`~corridorsb3.analysis.metrics.compute_metrics`'s, unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .metrics import _mean_of_ratios, intervention_samples
from .trajectories import Trajectories

#: Start positions (m) and corridors of two recordings may differ by this much and still be the same episodes.
SAME_EPISODE_TOL_M = 1e-6


@dataclass(frozen=True)
class PairedDifference:
    """I% of ``a`` minus I% of ``b`` on the same episodes, in percentage points.

    :param a_pct: I% of ``a`` over all the episodes.
    :param b_pct: I% of ``b`` over all the episodes.
    :param diff_pct: ``a_pct - b_pct``.
    :param low_pct: lower end of the bootstrap interval of the difference (resamples of ``sample_episodes``).
    :param high_pct: upper end.
    :param a_higher_share: share of resamples in which ``a``'s I% is above ``b``'s (of those where both have
        traversal samples, as the interval).
    :param episodes: episodes recorded.
    :param sample_episodes: episodes in each resample (the size of the table whose spread is wanted).
    :param confidence: the interval's coverage, e.g. 0.95.
    """

    a_pct: float
    b_pct: float
    diff_pct: float
    low_pct: float
    high_pct: float
    a_higher_share: float
    episodes: int
    sample_episodes: int
    confidence: float


def _check_same_episodes(a: Trajectories, b: Trajectories) -> None:
    if a.active.shape[0] != b.active.shape[0] or a.active.shape[2] != b.active.shape[2]:
        raise ValueError(f"not the same episodes: {a.active.shape[0]} x {a.active.shape[2]} aircraft against "
                         f"{b.active.shape[0]} x {b.active.shape[2]}")
    if (a.sep_min_m, a.dt) != (b.sep_min_m, b.dt):
        raise ValueError(f"not measured alike: separation {a.sep_min_m:g} m, step {a.dt:g} s against "
                         f"{b.sep_min_m:g} m, {b.dt:g} s")
    # Rows past an episode's own corridors are NaN (networks of different sizes in one batch).
    if a.corridors.shape != b.corridors.shape or not np.allclose(a.corridors, b.corridors, rtol=0.0,
                                                                 atol=SAME_EPISODE_TOL_M, equal_nan=True):
        raise ValueError("not the same episodes: the corridors differ")
    start_a, start_b = a.pos[:, 0], b.pos[:, 0]
    if not np.allclose(start_a, start_b, rtol=0.0, atol=SAME_EPISODE_TOL_M, equal_nan=True):
        raise ValueError("not the same episodes: the start positions differ (fly both with the same --seed)")


@dataclass(frozen=True)
class PairedSamples:
    """The ``(E, N)`` counts behind I% (:func:`~corridorsb3.analysis.metrics.intervention_samples`) of two
    recordings of the same E episodes: the expensive part, computed once for every interval read."""

    a_crowded: np.ndarray
    a_traversal: np.ndarray
    b_crowded: np.ndarray
    b_traversal: np.ndarray

    @classmethod
    def of(cls, a: Trajectories, b: Trajectories) -> "PairedSamples":
        """:raises ValueError: one line, where the recordings are not the same episodes."""
        _check_same_episodes(a, b)
        return cls(*intervention_samples(a), *intervention_samples(b))

    @property
    def episodes(self) -> int:
        return self.a_crowded.shape[0]

    def difference(self, idx: np.ndarray | slice) -> float:
        """I% of ``a`` minus I% of ``b`` over the episodes ``idx``, in percentage points."""
        return (_mean_of_ratios(self.a_crowded[idx], self.a_traversal[idx])
                - _mean_of_ratios(self.b_crowded[idx], self.b_traversal[idx]))

    def bootstrap(self, *, sample_episodes: int | None = None, resamples: int = 4000, confidence: float = 0.95,
                  seed: int = 0) -> PairedDifference:
        """See :func:`paired_intervention`."""
        e = self.episodes
        k = e if sample_episodes is None else sample_episodes
        if not isinstance(k, int) or k < 1 or resamples < 1 or not 0.0 < confidence < 1.0:
            raise ValueError(f"need sample_episodes >= 1, resamples >= 1 and 0 < confidence < 1 "
                             f"(got {k}, {resamples}, {confidence})")
        rng = np.random.default_rng(seed)
        diffs = np.array([self.difference(rng.integers(0, e, k)) for _ in range(resamples)])
        tail = 100.0 * (1.0 - confidence) / 2.0
        a_pct = _mean_of_ratios(self.a_crowded, self.a_traversal)
        b_pct = _mean_of_ratios(self.b_crowded, self.b_traversal)
        return PairedDifference(a_pct=a_pct, b_pct=b_pct, diff_pct=a_pct - b_pct,
                                low_pct=float(np.nanpercentile(diffs, tail)),
                                high_pct=float(np.nanpercentile(diffs, 100.0 - tail)),
                                a_higher_share=float(np.mean(diffs[np.isfinite(diffs)] > 0)), episodes=e,
                                sample_episodes=k, confidence=confidence)


def paired_intervention(a: Trajectories, b: Trajectories, *, sample_episodes: int | None = None,
                        resamples: int = 4000, confidence: float = 0.95, seed: int = 0) -> PairedDifference:
    """Bootstrap the difference of I% between ``a`` and ``b``, resampling episodes with the same indices for both.

    :param a: trajectories ``(E, T+1, N)`` of one controller.
    :param b: the same E episodes flown by another (the same seed and scenario).
    :param sample_episodes: episodes per resample (default: E); e.g. 100 to see the spread of a 100-episode table.
    :param resamples: bootstrap resamples.
    :param confidence: coverage of the central interval, in (0, 1).
    :param seed: seed of the resampling.
    :raises ValueError: one line, where the recordings are not the same episodes or an argument is out of range.
    """
    return PairedSamples.of(a, b).bootstrap(sample_episodes=sample_episodes, resamples=resamples,
                                            confidence=confidence, seed=seed)
