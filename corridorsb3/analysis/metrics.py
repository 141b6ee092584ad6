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
- NMAC (near mid-air collision): a pair of active aircraft closer than :data:`NMAC_M` (500 ft), counted once per
  encounter, from the first sample below it to the first sample at or above it again (or until one of the two
  leaves); per 1,000 aircraft flown (a fleet's aircraft, a stream's spawned), and the share of episodes with one;
- filter-active %: share of active aircraft-steps in which a deconfliction layer changed the action;
- S% by the authors' rule (their runner's ``get_fraction_episodes``): share of all aircraft that exited the last
  corridor of their route (through its gates, as replayed above), whether or not they reached the goal;
- T by the authors' rule (their runner's ``time_taken[-1]``): per episode, the first time the last-indexed aircraft
  is within :data:`AUTHORS_GOAL_THRESHOLD_M` of its goal, or the episode's length if it never is; mean.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..sim import sample_pairs as pair_search
from ..sim.geometry import CLENGTH, CWIDTH, frame_of_rows as _frame, gate_crossed, pairwise
from ..sim.scenario import ALOFT, ARRIVED
from .trajectories import Trajectories


#: A near mid-air collision's distance: 500 ft, manned aviation's horizontal NMAC, m.
NMAC_M = 152.4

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
    nmac_count: int
    nmac_per_1000: float
    nmac_episodes_pct: float

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in asdict(self).items()}


def replay_route(tr: Trajectories) -> tuple[np.ndarray, np.ndarray]:
    """Current corridor ``(E, T+1, N)`` at every sample, ``-1`` from the exit of the route's last corridor on
    (phase 3 has no current corridor), and ``(E, N)`` whether the whole route was flown through its gates
    (every corridor entered through its entrance and left through its exit, in order). For a stream, each slot's
    flights are replayed in turn (a flight's last move ends at its recorded exit position, since its slot's sample
    may hold the next aircraft), and the second array is ``(E, F)``: per flight."""
    e, t1, n = tr.active.shape
    m = e * n
    pos = tr.pos.transpose(1, 0, 2, 3).reshape(t1, m, 2)
    active = tr.active.transpose(1, 0, 2).reshape(t1, m)
    if tr.is_stream:
        # A slot's route is its current flight's, from the sample the flight appears: replayed afresh there.
        flight = tr.flight.transpose(1, 0, 2).reshape(t1, m)
        episode_of = np.repeat(np.arange(e), n)
        routes = tr.flight_route.reshape(e * tr.flight_route.shape[1], -1)
        stride = tr.flight_route.shape[1]
        route = np.where(flight[0][:, None] >= 0, routes[episode_of * stride + np.maximum(flight[0], 0)], -1)
    else:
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
    completed = np.zeros(tr.flight_slot.shape, dtype=bool) if tr.is_stream else None
    for t in range(1, t1):
        after = pos[t]
        if tr.is_stream:
            # A slot that another aircraft takes at sample t: its last one's move of step t ends where it left.
            fresh = np.flatnonzero(flight[t] != flight[t - 1])
            owner = flight[t - 1].copy()
            if fresh.size:
                after = after.copy()
                old = owner[fresh]
                left_now = (old >= 0) & (tr.flight_exit_step[episode_of[fresh], np.maximum(old, 0)] == t)
                after[fresh[left_now]] = tr.flight_exit_pos[episode_of[fresh[left_now]], old[left_now]]
        rows = cors[rows_of, np.maximum(cur, 0)]
        s0, l0 = _frame(rows, pos[t - 1])
        s1, l1 = _frame(rows, after)
        moving = active[t - 1] & ~finished & (cur >= 0)
        if tr.is_stream and fresh.size:
            moving[fresh[~left_now]] = False   # the sample before was no aircraft's move into this one
        half = 0.5 * rows[:, CWIDTH]
        entered = moving & ~inside & gate_crossed(s0, s1, l0, l1, np.zeros(m), half)
        inside |= entered
        exited = moving & inside & gate_crossed(s0, s1, l0, l1, rows[:, CLENGTH], half)
        leg += exited
        finished |= exited & (leg >= n_legs)
        advance = exited & (leg < n_legs)
        cur[advance] = route[advance, leg[advance]]
        inside[advance] = False
        if tr.is_stream:
            done = finished & (owner >= 0)
            completed[episode_of[done], owner[done]] = True
            if fresh.size:   # the new aircraft's replay starts at its first corridor
                route[fresh] = routes[episode_of[fresh] * stride + flight[t, fresh]]
                n_legs[fresh] = (route[fresh] >= 0).sum(axis=1)
                leg[fresh], cur[fresh], inside[fresh], finished[fresh] = 0, route[fresh, 0], False, False
        current[t] = np.where(finished, -1, cur)
    if completed is not None:
        return current.reshape(t1, e, n).transpose(1, 0, 2), completed
    return current.reshape(t1, e, n).transpose(1, 0, 2), finished.reshape(e, n)


def pairwise_distances(tr: Trajectories) -> np.ndarray:
    """``(E, T+1, N, N)`` distances between aircraft active at the same sample; ``inf`` otherwise."""
    return pairwise(tr.pos, tr.active)[2]


def _mean_of_ratios(num: np.ndarray, den: np.ndarray) -> float:
    has = den > 0
    return float(100.0 * np.mean(num[has] / den[has])) if has.any() else float("nan")


def _traversal(tr: Trajectories) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(E, T+1, N)`` traversal samples and in-bounds traversal samples, and :func:`replay_route`'s second array
    (route completed)."""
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
    crowded = traversal & (nearest_distance(tr) < tr.sep_min_m)
    return per_aircraft(tr, crowded), per_aircraft(tr, traversal)


def per_aircraft(tr: Trajectories, samples: np.ndarray) -> np.ndarray:
    """``(E, A)`` counts of ``samples`` ``(E, T+1, N)`` (bool) per aircraft: per slot for a fixed fleet (``A = N``),
    per flight for a stream (``A = F``, counting a slot's samples while that flight holds it)."""
    if not tr.is_stream:
        return samples.sum(axis=1)
    e, f = tr.flight_slot.shape
    key = np.arange(e)[:, None, None] * f + tr.flight
    hit = samples & (tr.flight >= 0)
    return np.bincount(key[hit], minlength=e * f).reshape(e, f)


def left_the_air(tr: Trajectories) -> np.ndarray:
    """``(E, A)`` the aircraft that the per-aircraft metrics count: every one of a fixed fleet; a stream's that
    left the air within the episode (arrived, or removed), not those aloft at its end or padding."""
    if not tr.is_stream:
        return np.ones(tr.arrival_step.shape, dtype=bool)
    return tr.flight_reason > ALOFT


def nearest_distance(tr: Trajectories) -> np.ndarray:
    """``(E, T+1, N)`` each active aircraft's distance to the nearest other active aircraft of its sample, m
    (``inf`` for none, and for an inactive one)."""
    e, t1, n = tr.active.shape
    return pair_search.nearest_distance(tr.pos.reshape(e * t1, n, 2), tr.active.reshape(e * t1, n)).reshape(e, t1, n)


def close_pairs(tr: Trajectories, radius_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every pair ``i < j`` of active aircraft of one sample closer than ``radius_m`` (strictly: a loss of separation
    is a distance under the minimum): episode, sample, ``i``, ``j`` and distance (m), each ``(P,)``, ordered by
    episode, sample, ``i``, ``j`` (:func:`~corridorsb3.sim.sample_pairs.sample_pairs`, not all pairs)."""
    e, t1, n = tr.active.shape
    k, i, j, d = pair_search.sample_pairs(tr.pos.reshape(e * t1, n, 2), tr.active.reshape(e * t1, n), radius_m)
    under = d < radius_m
    k, i, j, d = k[under], i[under], j[under], d[under]
    return k // t1, k % t1, i, j, d


def compute_metrics(tr: Trajectories) -> Metrics:
    """All metrics of one batch of episodes (a fixed fleet's, or a stream's: module docstring)."""
    traversal, in_bounds, completed = _traversal(tr)
    nearest = nearest_distance(tr)
    crowded = traversal & (nearest < tr.sep_min_m)
    counted = left_the_air(tr)
    n_traversal = per_aircraft(tr, traversal)[counted]
    conformance = _mean_of_ratios(per_aircraft(tr, in_bounds)[counted], n_traversal)
    intervention = _mean_of_ratios(per_aircraft(tr, crowded)[counted], n_traversal)

    if tr.is_stream:
        arrived = tr.flight_reason == ARRIVED
        left = arrived | (tr.flight_reason > ARRIVED)
        success = float(100.0 * (arrived & completed).sum() / left.sum()) if left.any() else float("nan")
        aloft_s = (tr.flight_exit_step - tr.flight_entry_step)[arrived] * tr.dt
        completion = float(aloft_s.mean()) if aloft_s.size else float("nan")
        authors_success = float(100.0 * completed[left].mean()) if left.any() else float("nan")
        authors_t = float("nan")   # "the last-indexed aircraft" of a fixed fleet has no counterpart in a stream
        free_flight = float(np.nanmean(flight_free_flight_s(tr)[arrived])) if arrived.any() else float("nan")
    else:
        arrived = tr.arrival_step >= 0
        success = float(100.0 * np.mean(arrived & completed))
        last = np.where(arrived.all(axis=1), tr.arrival_step.max(axis=1), tr.episode_lengths) * tr.dt
        completion = float(np.mean(last))
        authors_success, authors_t = float(100.0 * np.mean(completed)), authors_completion(tr)
        free_flight = free_flight_time(tr)

    ep, t, i, j, pair_d = close_pairs(tr, tr.sep_min_m)   # the violating pair-samples, in (e, t, i, j) order
    dd = tr.sep_min_m - pair_d
    in_corridor = traversal[ep, t, i] | traversal[ep, t, j]   # V_e, episode by episode
    per_episode = episode_delta_d(ep[in_corridor], dd[in_corridor], tr.n_episodes)
    finite = nearest[np.isfinite(nearest)]
    return Metrics(
        conformance_pct=conformance,
        success_pct=success,
        completion_s=completion,
        free_flight_s=free_flight,
        delta_d_mean_m=float(dd.mean()) if dd.size else 0.0,
        delta_d_std_m=float(dd.std()) if dd.size else 0.0,
        delta_d_count=int(dd.size),
        delta_d_episode_median_m=float(np.median(per_episode)),
        delta_d_episode_mean_m=float(per_episode.mean()),
        delta_d_episode_std_m=float(per_episode.std()),
        clean_episodes_pct=float(100.0 * np.mean(np.bincount(ep[in_corridor], minlength=tr.n_episodes) == 0)),
        intervention_pct=intervention,
        metering_pct=metering_conformance(tr),
        min_separation_m=float(finite.min()) if finite.size else float("nan"),
        los_episodes_pct=float(100.0 * np.mean(np.bincount(ep, minlength=tr.n_episodes) > 0)),
        filter_active_pct=filter_active_share(tr),
        success_authors_pct=authors_success,
        completion_authors_s=authors_t,
        # The close pairs under the separation hold those under NMAC_M where the separation is the larger.
        **nmac_figures(tr, None if tr.sep_min_m < NMAC_M else (ep, t, i, j, pair_d)),
    )


def nmac_encounters(tr: Trajectories, pairs: tuple[np.ndarray, ...] | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The NMAC encounters: a run of consecutive samples in which the same two aircraft are both active and closer
    than :data:`NMAC_M`, counted at its first sample. Returns episode, sample, ``i``, ``j`` (slots, ``i < j``) of
    each encounter's first sample, ``(P,)`` each. In a stream a pair is two aircraft, not two slots: a slot that
    another aircraft takes starts another pair.

    :param pairs: :func:`close_pairs` of ``tr`` at a radius of at least :data:`NMAC_M`, when the caller has them.
    """
    ep, t, i, j, d = close_pairs(tr, NMAC_M) if pairs is None else pairs
    if pairs is not None:   # :func:`close_pairs` of a radius at least NMAC_M, in its order
        under = d < NMAC_M
        ep, t, i, j = ep[under], t[under], i[under], j[under]
    who_i = tr.flight[ep, t, i] if tr.is_stream else i
    who_j = tr.flight[ep, t, j] if tr.is_stream else j
    order = np.lexsort((t, who_j, who_i, j, i, ep))             # pair by pair, samples in order
    same = np.ones(order.size, dtype=bool)
    for a in (ep, i, j, who_i, who_j):
        sa = a[order]
        same[1:] &= sa[1:] == sa[:-1]
    st = t[order]
    same[1:] &= st[1:] == st[:-1] + 1
    same[:1] = False
    first = np.sort(order[~same])                               # back in (episode, sample, i, j) order
    return ep[first], t[first], i[first], j[first]


def nmac_figures(tr: Trajectories, pairs: tuple[np.ndarray, ...] | None = None) -> dict[str, float | int]:
    """``nmac_count``, ``nmac_per_1000`` (encounters per 1,000 aircraft flown) and ``nmac_episodes_pct``."""
    ep, _, _, _ = nmac_encounters(tr, pairs)
    flown = int((tr.flight_slot >= 0).sum()) if tr.is_stream else tr.n_episodes * tr.n_agents
    return {"nmac_count": int(ep.size), "nmac_per_1000": 1000.0 * ep.size / flown if flown else float("nan"),
            "nmac_episodes_pct": float(100.0 * np.mean(np.bincount(ep, minlength=tr.n_episodes) > 0))}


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


def episode_delta_d(episode: np.ndarray, shortfall_m: np.ndarray, n_episodes: int) -> np.ndarray:
    """``(E,)`` per-episode shortfall: the mean of ``shortfall_m`` ``(P,)`` (``d_s - d`` of the counted pair-samples)
    over the pair-samples of each ``episode`` ``(P,)``, 0 for an episode without any."""
    k = np.bincount(episode, minlength=n_episodes)
    total = np.bincount(episode, weights=shortfall_m, minlength=n_episodes)
    return np.where(k > 0, total / np.maximum(k, 1), 0.0)


def free_flight_time(tr: Trajectories) -> float:
    """Mean over episodes of the longest straight-leg route time at ``v_max``: start -> each corridor's
    entrance, through it, ... -> the goal. Aircraft whose goal was never assigned are left out."""
    out = _route_times(tr, tr.route, tr.goal, tr.pos[:, 0], tr.aircraft_v_max_mps)
    per_episode = np.array([np.nanmax(r) if np.isfinite(r).any() else np.nan for r in out])
    return float(np.nanmean(per_episode)) if np.isfinite(per_episode).any() else float("nan")


def flight_free_flight_s(tr: Trajectories) -> np.ndarray:
    """``(E, F)`` each flight of a stream's straight-leg route time at ``v_max``, s, from where it appeared (NaN
    where no goal was assigned, and for padding): the reference of its delay."""
    return _route_times(tr, tr.flight_route, tr.flight_goal, tr.flight_entry_pos, tr.flight_v_max_mps)


def _route_times(tr: Trajectories, route: np.ndarray, goal: np.ndarray, start: np.ndarray,
                 v_max_mps: np.ndarray | None = None) -> np.ndarray:
    """``(E, A)`` straight-leg route times at ``v_max``, s: from ``start`` ``(E, A, 2)`` to each corridor's entrance,
    through it, ... -> the ``goal`` ``(E, A, 2)``, over ``route`` ``(E, A, R)``; NaN without a goal or a route.

    :param v_max_mps: ``(E, A)`` each one's own maximum speed (mixed types); ``None``: ``tr.v_max_mps``."""
    e, a = route.shape[:2]
    out = np.full((e, a), np.nan)
    for ei in range(e):
        for i in range(a):
            legs = route[ei, i][route[ei, i] >= 0]
            g = goal[ei, i]
            if not np.all(np.isfinite(g)) or legs.size == 0:
                continue
            p = start[ei, i]
            length = 0.0
            for c in legs:
                x, y, h, L, _ = tr.corridors[ei, c]
                length += np.hypot(x - p[0], y - p[1]) + L
                p = np.array([x + L * np.cos(h), y + L * np.sin(h)])
            out[ei, i] = (length + np.hypot(*(g - p))) / (tr.v_max_mps if v_max_mps is None else v_max_mps[ei, i])
    return out


def metering_conformance(tr: Trajectories) -> float:
    """Share (%) of consecutive arrivals at one goal spaced at least that goal's metering interval apart, over the
    metered goals; NaN where no goal is metered (nothing to conform to)."""
    if tr.goal_interval_s is None and tr.metering_interval_s <= 0:
        return float("nan")
    if tr.is_stream:
        steps = np.where(tr.flight_reason == ARRIVED, tr.flight_exit_step, -1)
        goal, own = tr.flight_goal, tr.flight_goal_interval_s
    else:
        steps, goal, own = tr.arrival_step, tr.goal, tr.goal_interval_s
    ok = total = 0
    for ei in range(tr.n_episodes):
        arrived = np.flatnonzero(steps[ei] >= 0)
        if arrived.size < 2:
            continue
        goals = np.round(goal[ei, arrived], 3)
        for g in np.unique(goals, axis=0):
            at_g = arrived[(goals == g).all(axis=1)]
            times = np.sort(steps[ei, at_g]) * tr.dt
            gaps = np.diff(times)
            interval = tr.metering_interval_s if own is None else own[ei, at_g[0]]
            if not interval > 0:
                continue   # an unmetered goal
            ok += int((gaps >= interval - 1e-9).sum())
            total += gaps.size
    return float(100.0 * ok / total) if total else float("nan")

