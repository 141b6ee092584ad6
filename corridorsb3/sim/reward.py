"""Reward of Sec. III.B, term by term, for one step. Terms are returned separately so they can be plotted."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import RewardConfig
from .geometry import clamp, not_self, pairwise

TERMS = ("separation", "phase", "progress", "transition", "alignment", "wrong_phase", "conflict", "boundary", "goal")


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
    # Offsets (m) of the other aircraft of the episode, j relative to i, and their distances whatever their
    # state, (N, n) with n the aircraft per episode: the engine's snapshot; computed from ``pos`` when absent.
    aircraft_dx: np.ndarray | None = None
    aircraft_dy: np.ndarray | None = None
    aircraft_dist: np.ndarray | None = None


def front_back_distances(pos: np.ndarray, heading: np.ndarray, counted: np.ndarray, episodes: int = 1,
                         offsets: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance to the nearest counted aircraft of the same episode in front and behind (body-frame x > 0 /
    <= 0), and to the nearest of all; ``inf`` where there is none. Rows are ``episodes`` equal, contiguous
    episodes. Shapes ``(M,)``.

    :param offsets: ``(dx, dy, dist)`` ``(M, n)`` of the episode's aircraft relative to each row, whatever their
        state (the engine's snapshot); computed from ``pos`` when ``None``.
    """
    m = pos.shape[0]
    n = m // episodes
    c = counted.reshape(episodes, n)
    if offsets is None:
        dx, dy, dist = pairwise(pos.reshape(episodes, n, 2), c)                  # (B, N, N): j rel. i
    else:
        dx, dy, raw = (a.reshape(episodes, n, n) for a in offsets)
        dist = np.where(c[:, None, :] & c[:, :, None] & not_self(n), raw, np.inf)
    h = heading.reshape(episodes, n)
    ahead = dx * np.cos(h)[..., None] + dy * np.sin(h)[..., None] > 0.0
    front = np.where(ahead, dist, np.inf).min(axis=2, initial=np.inf)
    back = np.where(ahead, np.inf, dist).min(axis=2, initial=np.inf)
    return front.reshape(m), back.reshape(m), dist.min(axis=2, initial=np.inf).reshape(m)


def step_reward(weights: RewardConfig, separation_m: float, ev: StepEvents,
                episodes: int = 1) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Total reward ``(M,)`` (clipped, zero for uncounted aircraft) and each term ``(M,)`` before clipping.

    :param episodes: rows are this many equal, contiguous episodes (aircraft interact only within one).
    """
    given = None if ev.aircraft_dist is None else (ev.aircraft_dx, ev.aircraft_dy, ev.aircraft_dist)
    front, back, nearest = front_back_distances(ev.pos, ev.heading, ev.counted, episodes, offsets=given)
    ds = separation_m
    reach = ds + weights.separation_margin_m
    sep = (np.maximum(0.0, reach - front) + np.maximum(0.0, reach - back)) / ds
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
    total = clamp(rows.sum(axis=0), -weights.clip, weights.clip)
    return total, dict(zip(TERMS, rows))
