"""The paper's metrics (Sec. IV.C), as pure functions of recorded :class:`Trajectories`.

Nothing here reads the environment: the current corridor of each aircraft at each step is replayed from its
positions and route with the same gate rule as the env (entry and exit count only through the gates).

Definitions (README, *Metrics*):

- traversal samples of aircraft i: the steps where i is active, has a current corridor (it has not yet left
  the last corridor of its route: phase 3 has none) and that corridor's along-axis coordinate s is in [0, L];
- C%: per aircraft, in-bounds (|lateral| <= w/2) traversal samples over traversal samples; mean over aircraft
  (that have any) and episodes;
- S%: share of all aircraft that arrive within the episode having entered and exited every corridor of their
  route through its gates;
- T: per episode, the time of the last arrival, or the episode length if some aircraft does not arrive; mean;
- delta d, pooled: for every pair of active aircraft at every step closer than d_s, d_s - d; mean and std
  over all such pair-steps of all episodes;
- delta d, per episode (the form of the authors' evaluation code): V_e is the set of (pair, step) of episode e
  in which both aircraft are active, closer than d_s, and at least one of them is in a traversal sample;
  dd_e = mean of d_s - d over V_e, or 0 when V_e is empty; median, mean and std over the episodes, and the
  share of episodes with V_e empty (clean episodes);
- I%: per aircraft, traversal samples in which another active aircraft is closer than d_s, over traversal
  samples; mean over aircraft and episodes;
- M%: share of consecutive arrivals at one goal spaced at least the metering interval apart (metered goals only;
  none without metering);
- losses of separation: the pooled count above (pair-steps under d_s) and the share of episodes with any;
- filter-active %: share of active aircraft-steps in which a deconfliction layer changed the action;
- S% by the authors' rule (their runner's ``get_fraction_episodes``): share of all aircraft that exited the last
  corridor of their route (through its gates, as replayed above), whether or not they reached the goal;
- T by the authors' rule (their runner's ``time_taken[-1]``): per episode, the first time the last-indexed aircraft
  is within :data:`AUTHORS_GOAL_THRESHOLD_M` of its goal, or the episode's length if it never is; mean.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..sim.geometry import CLENGTH, CWIDTH, frame_of_rows as _frame, gate_crossed, pairwise
from .trajectories import Trajectories


#: The goal threshold of the authors' ``AirTaxiConfig`` (0.35 km), which their runner's T uses.
AUTHORS_GOAL_THRESHOLD_M = 350.0


@dataclass(frozen=True)
class Metrics:
    """One row of the results table. Percentages are 0..100; NaN where a metric has no samples."""

    conformance_pct: float
    success_pct: float
    completion_s: float
    free_flight_s: float
    delta_d_mean_m: float
    delta_d_std_m: float
    delta_d_count: int
    delta_d_episode_median_m: float
    delta_d_episode_mean_m: float
    delta_d_episode_std_m: float
    clean_episodes_pct: float
    intervention_pct: float
    metering_pct: float
    min_separation_m: float
    los_episodes_pct: float
    filter_active_pct: float
    success_authors_pct: float
    completion_authors_s: float

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in asdict(self).items()}


def replay_route(tr: Trajectories) -> tuple[np.ndarray, np.ndarray]:
    """Current corridor ``(E, T+1, N)`` at every sample, ``-1`` from the exit of the route's last corridor on
    (phase 3 has no current corridor), and ``(E, N)`` whether the whole route was flown through its gates
    (every corridor entered through its entrance and left through its exit, in order)."""
    e, t1, n = tr.active.shape
    m = e * n
    pos = tr.pos.transpose(1, 0, 2, 3).reshape(t1, m, 2)
    active = tr.active.transpose(1, 0, 2).reshape(t1, m)
    route = tr.route.reshape(m, -1)
    n_legs = (route >= 0).sum(axis=1)
    cors = np.repeat(tr.corridors, n, axis=0)                                  # (M, C, 5)
    rows_of = np.arange(m)
    leg = np.zeros(m, dtype=int)
    cur = route[:, 0].copy()
    inside = np.zeros(m, dtype=bool)                                            # entered the current corridor
    finished = np.zeros(m, dtype=bool)
    current = np.empty((t1, m), dtype=int)
    current[0] = cur
    for t in range(1, t1):
        rows = cors[rows_of, np.maximum(cur, 0)]
        s0, l0 = _frame(rows, pos[t - 1])
        s1, l1 = _frame(rows, pos[t])
        moving = active[t - 1] & ~finished & (cur >= 0)
        half = 0.5 * rows[:, CWIDTH]
        entered = moving & ~inside & gate_crossed(s0, s1, l0, l1, np.zeros(m), half)
        inside |= entered
        exited = moving & inside & gate_crossed(s0, s1, l0, l1, rows[:, CLENGTH], half)
        leg += exited
        finished |= exited & (leg >= n_legs)
        advance = exited & (leg < n_legs)
        cur[advance] = route[advance, leg[advance]]
        inside[advance] = False
        current[t] = np.where(finished, -1, cur)
    return current.reshape(t1, e, n).transpose(1, 0, 2), finished.reshape(e, n)


def pairwise_distances(tr: Trajectories) -> np.ndarray:
    """``(E, T+1, N, N)`` distances between aircraft active at the same sample; ``inf`` otherwise."""
    return pairwise(tr.pos, tr.active)[2]


def _mean_of_ratios(num: np.ndarray, den: np.ndarray) -> float:
    has = den > 0
    return float(100.0 * np.mean(num[has] / den[has])) if has.any() else float("nan")


def _traversal(tr: Trajectories) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(E, T+1, N)`` traversal samples and in-bounds traversal samples, and ``(E, N)`` route completed."""
    e, t1, n = tr.active.shape
    current, completed = replay_route(tr)
    rows = tr.corridors[np.arange(e)[:, None, None], np.maximum(current, 0)]     # (E, T+1, N, 5)
    s, lat = _frame(rows.reshape(-1, 5), tr.pos.reshape(-1, 2))
    s, lat = s.reshape(e, t1, n), lat.reshape(e, t1, n)
    traversal = tr.active & (current >= 0) & (s >= 0) & (s <= rows[..., CLENGTH])
    return traversal, traversal & (np.abs(lat) <= 0.5 * rows[..., CWIDTH]), completed


def intervention_samples(tr: Trajectories) -> tuple[np.ndarray, np.ndarray]:
    """``(E, N)`` counts behind I%: each aircraft's traversal samples with another active aircraft closer than
    the separation, and its traversal samples. I% is the mean of their ratio over the aircraft that have any
    traversal sample (:func:`compute_metrics`)."""
    traversal, _, _ = _traversal(tr)
    crowded = _crowded(traversal, pairwise_distances(tr), tr.sep_min_m)
    return crowded.sum(axis=1), traversal.sum(axis=1)


def _crowded(traversal: np.ndarray, dist: np.ndarray, sep_min_m: float) -> np.ndarray:
    """``(E, T+1, N)`` traversal samples with another active aircraft closer than ``sep_min_m`` (I%'s numerator)."""
    return traversal & (dist.min(axis=3) < sep_min_m)


def compute_metrics(tr: Trajectories) -> Metrics:
    """All metrics of one batch of episodes."""
    n = tr.active.shape[2]
    traversal, in_bounds, completed = _traversal(tr)
    dist = pairwise_distances(tr)
    crowded = _crowded(traversal, dist, tr.sep_min_m)
    conformance = _mean_of_ratios(in_bounds.sum(axis=1).ravel(), traversal.sum(axis=1).ravel())
    intervention = _mean_of_ratios(crowded.sum(axis=1).ravel(), traversal.sum(axis=1).ravel())

    arrived = tr.arrival_step >= 0
    success = float(100.0 * np.mean(arrived & completed))
    last = np.where(arrived.all(axis=1), tr.arrival_step.max(axis=1), tr.episode_lengths) * tr.dt
    completion = float(np.mean(last))

    iu = np.triu_indices(n, k=1)
    pair_d = dist[:, :, iu[0], iu[1]]                                           # (E, T+1, P)
    violating = pair_d < tr.sep_min_m
    dd = tr.sep_min_m - pair_d[violating]
    finite = pair_d[np.isfinite(pair_d)]
    in_corridor = violating & (traversal[:, :, iu[0]] | traversal[:, :, iu[1]])  # V_e, episode by episode
    per_episode = episode_delta_d(pair_d, in_corridor, tr.sep_min_m)
    return Metrics(
        conformance_pct=conformance,
        success_pct=success,
        completion_s=completion,
        free_flight_s=free_flight_time(tr),
        delta_d_mean_m=float(dd.mean()) if dd.size else 0.0,
        delta_d_std_m=float(dd.std()) if dd.size else 0.0,
        delta_d_count=int(dd.size),
        delta_d_episode_median_m=float(np.median(per_episode)),
        delta_d_episode_mean_m=float(per_episode.mean()),
        delta_d_episode_std_m=float(per_episode.std()),
        clean_episodes_pct=float(100.0 * np.mean(~in_corridor.any(axis=(1, 2)))),
        intervention_pct=intervention,
        metering_pct=metering_conformance(tr),
        min_separation_m=float(finite.min()) if finite.size else float("nan"),
        los_episodes_pct=float(100.0 * np.mean(violating.any(axis=(1, 2)))),
        filter_active_pct=filter_active_share(tr),
        success_authors_pct=float(100.0 * np.mean(completed)),
        completion_authors_s=authors_completion(tr),
    )


def authors_completion(tr: Trajectories) -> float:
    """T by the authors' rule: mean over episodes of the first time (s) the last-indexed aircraft is within
    :data:`AUTHORS_GOAL_THRESHOLD_M` of its goal, or the episode's length where it never is."""
    last = tr.pos[:, :, -1]                                                     # (E, T+1, 2)
    goal = tr.goal[:, -1]                                                       # (E, 2)
    with np.errstate(invalid="ignore"):
        near = np.hypot(*(last - goal[:, None]).transpose(2, 0, 1)) <= AUTHORS_GOAL_THRESHOLD_M
    steps = np.arange(tr.pos.shape[1])[None, :] <= tr.episode_lengths[:, None]
    near &= steps
    first = np.where(near.any(axis=1), near.argmax(axis=1), tr.episode_lengths)
    return float(np.mean(first * tr.dt))


def filter_active_share(tr: Trajectories) -> float:
    """Share (%) of active aircraft-steps (steps that began with the aircraft active) in which the
    deconfliction layer changed the action."""
    acted = tr.active[:, :-1]
    if tr.episode_steps is not None:  # an episode's samples past its own end (padding) began no step
        acted = acted & (np.arange(tr.n_steps)[None, :, None] < tr.episode_lengths[:, None, None])
    n = int(acted.sum())
    return float(100.0 * (tr.intervened[:, 1:] & acted).sum() / n) if n else 0.0


def episode_delta_d(pair_d: np.ndarray, counted: np.ndarray, sep_min_m: float) -> np.ndarray:
    """``(E,)`` per-episode shortfall: the mean of ``sep_min_m - d`` over the pair-steps ``counted``
    ``(E, T+1, P)`` of each episode, 0 for an episode without any."""
    shortfall = np.where(counted, sep_min_m - np.where(counted, pair_d, sep_min_m), 0.0)
    k = counted.sum(axis=(1, 2))
    return np.where(k > 0, shortfall.sum(axis=(1, 2)) / np.maximum(k, 1), 0.0)


def free_flight_time(tr: Trajectories) -> float:
    """Mean over episodes of the longest straight-leg route time at ``v_max``: start -> each corridor's
    entrance, through it, ... -> the goal. Aircraft whose goal was never assigned are left out."""
    e, _, n = tr.active.shape
    out = np.full((e, n), np.nan)
    for ei in range(e):
        for i in range(n):
            legs = tr.route[ei, i][tr.route[ei, i] >= 0]
            goal = tr.goal[ei, i]
            if not np.all(np.isfinite(goal)) or legs.size == 0:
                continue
            p = tr.pos[ei, 0, i]
            length = 0.0
            for c in legs:
                x, y, h, L, _ = tr.corridors[ei, c]
                length += np.hypot(x - p[0], y - p[1]) + L
                p = np.array([x + L * np.cos(h), y + L * np.sin(h)])
            out[ei, i] = (length + np.hypot(*(goal - p))) / tr.v_max_mps
    per_episode = np.array([np.nanmax(r) if np.isfinite(r).any() else np.nan for r in out])
    return float(np.nanmean(per_episode)) if np.isfinite(per_episode).any() else float("nan")


def metering_conformance(tr: Trajectories) -> float:
    """Share (%) of consecutive arrivals at one goal spaced at least that goal's metering interval apart, over the
    metered goals; NaN where no goal is metered (nothing to conform to)."""
    if tr.goal_interval_s is None and tr.metering_interval_s <= 0:
        return float("nan")
    ok = total = 0
    for ei in range(tr.n_episodes):
        arrived = np.flatnonzero(tr.arrival_step[ei] >= 0)
        if arrived.size < 2:
            continue
        goals = np.round(tr.goal[ei, arrived], 3)
        for g in np.unique(goals, axis=0):
            at_g = arrived[(goals == g).all(axis=1)]
            times = np.sort(tr.arrival_step[ei, at_g]) * tr.dt
            gaps = np.diff(times)
            interval = tr.metering_interval_s if tr.goal_interval_s is None else tr.goal_interval_s[ei, at_g[0]]
            if not interval > 0:
                continue   # an unmetered goal
            ok += int((gaps >= interval - 1e-9).sum())
            total += gaps.size
    return float(100.0 * ok / total) if total else float("nan")
