"""Reward of Sec. III.B, term by term, for one step. Terms are returned separately so they can be plotted."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .config import RewardConfig
from .geometry import CHEADING, CLENGTH, CWIDTH, clamp, pairwise, wrap_angle
from .neighbours import close_pairs, resolve
from .scenario import Phase

if TYPE_CHECKING:
    from .aircraft_types import AircraftLimits
    from .config import EnvConfig
    from .snapshot import Snapshot

# Plain ints: comparing arrays with IntEnum members costs an enum lookup each time.
_APPROACH, _INSIDE, _DEPARTED = (int(p) for p in (Phase.APPROACH, Phase.INSIDE, Phase.DEPARTED))

TERMS = ("separation", "phase", "progress", "transition", "alignment", "wrong_phase", "conflict", "boundary", "goal",
         "headway", "leader_speed", "time")


@dataclass
class StepEvents:
    """What happened to each of ``N`` aircraft in one step (post-step values).

    ``counted`` marks the aircraft that take part (active at the start of the step): only they are rewarded
    and only they count as neighbours.
    """

    counted: np.ndarray        # (N,) bool
    pos: np.ndarray            # (N, 2) m
    pos_before: np.ndarray     # (N, 2) m, at the start of the step
    heading: np.ndarray        # (N,) rad
    reference: np.ndarray      # (N, 2) m: entrance in phase 1, exit in phase 2, goal after the last exit
    gates_crossed: np.ndarray  # (N,) int: entrance/exit gates crossed in order this step
    near_entrance: np.ndarray  # (N,) bool: phase 1 and within the alignment radius of the entrance
    heading_error: np.ndarray  # (N,) rad, to the current corridor's axis
    wrong_phase: np.ndarray    # (N,) bool: inside the current corridor without entering through its gate
    out_of_bounds: np.ndarray  # (N,) bool: phase 2 and beyond a side wall
    arrived: np.ndarray        # (N,) bool: arrival accepted this step
    # How the spacing terms find the close pairs (ObservationConfig.neighbour_search): the same terms either way.
    neighbour_search: str = "auto"
    # For the #22 terms: the reference gate's unit normal (N, 2) and half width (N,) m (0 for a goal: a point),
    # each aircraft's route progress (N,) m and speed (N,) m/s, and the speed limits.
    reference_normal: np.ndarray | None = None
    reference_half_width_m: np.ndarray | None = None
    progress: np.ndarray | None = None
    speed: np.ndarray | None = None
    speed_range_mps: tuple[float | np.ndarray, float | np.ndarray] = (0.0, 1.0)   # each aircraft's own, (N,)

    @classmethod
    def of_step(cls, config: "EnvConfig", cor: np.ndarray, phase: np.ndarray, pos: np.ndarray, pos_before: np.ndarray,
                heading: np.ndarray, speed: np.ndarray, counted: np.ndarray, snap: "Snapshot", gates: np.ndarray,
                arrived: np.ndarray, n_agents: int, limits: "AircraftLimits | None" = None) -> "StepEvents":
        """The events of a step the engine just took, from its post-step state.

        :param cor: ``(N, 5)`` each aircraft's current corridor row; ``phase`` ``(N,)`` in {1, 2, 3}.
        :param snap: the post-step :class:`~corridorsb3.sim.snapshot.Snapshot`; ``gates`` ``(N,)`` gates crossed.
        :param limits: each aircraft's limits (mixed types); ``None``: ``config.aircraft``'s.
        """
        alongside = (snap.s >= 0) & (snap.s <= cor[:, CLENGTH])
        inside = alongside & (np.abs(snap.lat) <= 0.5 * cor[:, CWIDTH])
        to_entrance = np.hypot(*(cor[:, :2] - pos).T)
        events = cls(
            counted=counted, pos=pos, pos_before=pos_before, heading=heading, reference=snap.reference,
            gates_crossed=gates, near_entrance=(phase == _APPROACH) & (to_entrance <= config.reward.alignment_radius_m),
            heading_error=wrap_angle(heading - cor[:, CHEADING]), wrong_phase=(phase == _APPROACH) & inside,
            # Outside the walls while level with the corridor: what the conformance metric counts.
            out_of_bounds=(phase == _INSIDE) & alongside & ~inside, arrived=arrived,
            neighbour_search=config.observation.neighbour_search,
        )
        if config.reward.gate_segments or config.reward.headway or config.reward.leader_speed:
            h = cor[:, CHEADING]
            events.reference_normal = np.stack([-np.sin(h), np.cos(h)], axis=1)
            events.reference_half_width_m = np.where(phase == _DEPARTED, 0.0, 0.5 * cor[:, CWIDTH])
            events.progress, events.speed = snap.progress, speed
            # The leader's bonus is its speed within its own range: a light aircraft at its top speed earns it all.
            events.speed_range_mps = ((config.aircraft.v_min_mps, config.aircraft.v_max_mps) if limits is None
                                      else (limits.v_min_mps, limits.v_max_mps))
        return events


def front_back_distances(pos: np.ndarray, heading: np.ndarray, counted: np.ndarray, episodes: int = 1
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance to the nearest counted aircraft of the same episode in front and behind (body-frame x > 0 /
    <= 0), and to the nearest of all; ``inf`` where there is none. Rows are ``episodes`` equal, contiguous
    episodes. Shapes ``(M,)``. Dense (all pairs, at any distance): the reward itself needs them only within its
    reach (:func:`step_reward`)."""
    return _front_back(*_counted_offsets(pos, counted, episodes), heading)


def _front_back(dx: np.ndarray, dy: np.ndarray, dist: np.ndarray, heading: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`front_back_distances` from :func:`_counted_offsets`' ``(B, N, N)`` arrays; ``heading`` ``(M,)``."""
    b, n, _ = dist.shape
    h = heading.reshape(b, n)
    ahead = dx * np.cos(h)[..., None] + dy * np.sin(h)[..., None] > 0.0
    front = np.where(ahead, dist, np.inf).min(axis=2, initial=np.inf)
    back = np.where(ahead, np.inf, dist).min(axis=2, initial=np.inf)
    return front.reshape(b * n), back.reshape(b * n), dist.min(axis=2, initial=np.inf).reshape(b * n)


def _counted_offsets(pos: np.ndarray, counted: np.ndarray, episodes: int
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(dx, dy, dist)`` ``(B, N, N)`` of aircraft j relative to i within each episode; ``dist`` is ``inf``
    unless both are counted (and for oneself)."""
    n = pos.shape[0] // episodes
    return pairwise(pos.reshape(episodes, n, 2), counted.reshape(episodes, n))


@dataclass
class _Pairs:
    """Directed pairs of counted aircraft of one episode, ``a`` seeing ``c`` (both ways round): flat rows
    ``(P,)``, and ``dx, dy`` of ``c`` relative to ``a`` and their distance ``(P,)``, m, as :func:`pairwise` has
    them."""

    a: np.ndarray
    c: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    dist: np.ndarray


def _close(ev: StepEvents, episodes: int, radius_m: float) -> _Pairs:
    """Every pair of counted aircraft within ``radius_m`` (and perhaps a few a hair beyond; see
    :func:`~corridorsb3.sim.neighbours.close_pairs`), both ways round."""
    i, j = close_pairs(ev.pos, ev.counted, episodes, radius_m)
    a, c = np.concatenate([i, j]), np.concatenate([j, i])
    dx = ev.pos[c, 0] - ev.pos[a, 0]
    dy = ev.pos[c, 1] - ev.pos[a, 1]
    return _Pairs(a, c, dx, dy, np.hypot(dx, dy))


def _front_back_of(pairs: _Pairs, heading: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_front_back` over the close pairs only: ``inf`` where an aircraft has none in front (behind, at
    all) among them. Minima are exact, so a row's value is the dense one wherever that lies within the pairs'
    radius."""
    m = heading.shape[0]
    # The cosines of the whole (M,) array, then gathered: the values the dense path multiplies by.
    ahead = pairs.dx * np.cos(heading)[pairs.a] + pairs.dy * np.sin(heading)[pairs.a] > 0.0
    front, back, nearest = np.full(m, np.inf), np.full(m, np.inf), np.full(m, np.inf)
    np.minimum.at(front, pairs.a[ahead], pairs.dist[ahead])
    np.minimum.at(back, pairs.a[~ahead], pairs.dist[~ahead])
    np.minimum.at(nearest, pairs.a, pairs.dist)
    return front, back, nearest


def step_reward(weights: RewardConfig, separation_m: float, ev: StepEvents,
                episodes: int = 1) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Total reward ``(M,)`` (clipped, zero for uncounted aircraft) and each term ``(M,)`` before clipping.

    :param episodes: rows are this many equal, contiguous episodes (aircraft interact only within one).

    The spacing terms see other aircraft only within a bounded distance: the separation term within
    ``reach = d_s + separation_margin_m`` (``max(0, reach - d)`` is 0 beyond), the conflict within ``d_s``, the
    headway within ``2 (d_s + v headway_s)``. So with ``ev.neighbour_search`` resolving to the k-d tree, only the
    pairs within the largest of those are formed (:func:`~corridorsb3.sim.neighbours.close_pairs`): every term is
    the same, bit for bit, as from all pairs.
    """
    ds = separation_m
    reach = ds + weights.separation_margin_m
    spacing = weights.headway or weights.leader_speed
    n = ev.pos.shape[0] // episodes
    if resolve(ev.neighbour_search, n) == "all-pairs":
        offsets = _counted_offsets(ev.pos, ev.counted, episodes)    # shared with the headway term
        front, back, nearest = _front_back(*offsets, ev.heading)
        pairs = None
    else:
        radius = max(reach, ds)
        if spacing and ev.counted.any():
            radius = max(radius, float((2.0 * (separation_m + ev.speed * weights.headway_s))[ev.counted].max()))
        pairs = _close(ev, episodes, radius)
        front, back, nearest = _front_back_of(pairs, ev.heading)
    sep = (np.maximum(0.0, reach - front) + np.maximum(0.0, reach - back)) / ds
    if weights.gate_segments:
        dist_km = _to_gate(ev, ev.pos) / 1000.0
        before_km = _to_gate(ev, ev.pos_before) / 1000.0
    else:
        dist_km = np.hypot(*(ev.reference - ev.pos).T) / 1000.0
        before_km = np.hypot(*(ev.reference - ev.pos_before).T) / 1000.0
    rows = np.stack([
        -weights.separation * sep,
        -weights.distance_per_km * dist_km,
        weights.progress_per_km * (before_km - dist_km),
        weights.transition * ev.gates_crossed,
        weights.alignment * np.cos(ev.heading_error) * ev.near_entrance,
        -weights.wrong_phase * ev.wrong_phase,
        -weights.conflict * (nearest < ds),
        -weights.boundary * ev.out_of_bounds,
        weights.goal * ev.arrived,
    ]) * ev.counted
    total = rows.sum(axis=0)
    headway = leader = np.zeros_like(total)
    if spacing:
        cost, leads = (_headway(weights, separation_m, ev, offsets[2]) if pairs is None
                       else _headway_of(weights, separation_m, ev, pairs))
        headway = -weights.headway * cost * ev.counted
        lo, hi = ev.speed_range_mps
        leader = weights.leader_speed * leads * clamp((ev.speed - lo) / (hi - lo), 0.0, 1.0) * ev.counted
        total = total + headway + leader   # only when set, so that the default reward stays bit for bit
    time = np.zeros_like(total)
    if weights.time:
        time = -weights.time * ev.counted
        total = total + time
    total = clamp(total, -weights.clip, weights.clip)
    return total, dict(zip(TERMS, [*rows, headway, leader, time]))


def _to_gate(ev: StepEvents, pos: np.ndarray) -> np.ndarray:
    """Distance (m) from ``pos`` to the nearest point of each aircraft's reference gate segment (a point for a
    goal)."""
    rel = pos - ev.reference
    across = clamp((rel * ev.reference_normal).sum(axis=1), -ev.reference_half_width_m, ev.reference_half_width_m)
    return np.hypot(*(rel - across[:, None] * ev.reference_normal).T)


def _headway(weights: RewardConfig, separation_m: float, ev: StepEvents,
             dist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per aircraft: the headway cost in [0, 1] to its leader, and whether it leads someone within the headway
    range (``(M,)`` each). ``dist``: :func:`_counted_offsets`' ``(B, N, N)`` distances."""
    episodes, n, _ = dist.shape
    m = episodes * n
    prog = ev.progress.reshape(episodes, n)
    ahead = prog[:, None, :] - prog[:, :, None]                                   # (B, i, j): j's lead over i
    want = separation_m + ev.speed.reshape(episodes, n) * weights.headway_s                # (B, i)
    near = np.isfinite(dist) & (dist < 2.0 * want[..., None]) & (ahead > 0)
    gap = np.where(near, ahead, np.inf).min(axis=2)                                      # (B, i)
    cost = clamp((want - gap) / (want - separation_m), 0.0, 1.0)
    cost = np.where(np.isfinite(gap), cost, 0.0)
    # j leads i within the range: i's gap to j is below i's wanted gap.
    follows = near & (ahead < want[..., None])
    leads = follows.any(axis=1)                                                          # (B, j)
    return cost.reshape(m), leads.reshape(m).astype(float)


def _headway_of(weights: RewardConfig, separation_m: float, ev: StepEvents,
                pairs: _Pairs) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_headway` over the close pairs (they hold every pair within the headway range), the same bits."""
    m = ev.pos.shape[0]
    prog = ev.progress
    want = separation_m + ev.speed * weights.headway_s                                    # (M,)
    ahead = prog[pairs.c] - prog[pairs.a]                                                 # c's lead over a
    near = (pairs.dist < 2.0 * want[pairs.a]) & (ahead > 0)
    gap = np.full(m, np.inf)
    np.minimum.at(gap, pairs.a[near], ahead[near])
    cost = clamp((want - gap) / (want - separation_m), 0.0, 1.0)
    cost = np.where(np.isfinite(gap), cost, 0.0)
    leads = np.zeros(m, dtype=bool)
    leads[pairs.c[near & (ahead < want[pairs.a])]] = True
    return cost, leads.astype(float)
