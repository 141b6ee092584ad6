"""Tactical deconfliction: a decentralised safety layer between the policy's actions and the aircraft.

A layer maps each aircraft's proposed action to the action it flies, and says whether it intervened. It sees
only what the aircraft senses: the other aircraft among the same ``max_nodes`` nearest entities within the
same ``sensing_radius_m`` as its observation (no central view), and their relative position and velocity.
Everything is vectorised over :class:`~corridorsb3.sim.engine.Fleet`'s flat arrays, episode by episode, and uses
only relative quantities, so rotating or translating the scene changes nothing. Actions stay normalised in
[-1, 1], so the flown commands always respect the turn-rate and acceleration limits; the dynamics keep the
speed in [v_min, v_max] and never reverse.

Methods (:data:`LAYERS`):

- ``none``: the proposed action.
- ``mvp``: state-based conflict detection with a look-ahead (closest point of approach within
  ``lookahead_s`` closer than ``margin * d_s``) and Modified Voltage Potential resolution (as BlueSky's
  ``mvp.py``: each aircraft of a conflicting pair takes half of the velocity change that moves the CPA to the
  protected radius), turned into an acceleration bound and a small turn; the cross-track part is damped,
  since in a 600 m corridor turning circles of 412 m-1.2 km leave little room: it resolves mostly by speed.
- ``cbf``: a collision-cone control barrier function on (turn rate, acceleration) for the unicycle. The
  barrier ``h = p.v + |p||v| cos(phi)`` (``p``, ``v``: the neighbour's relative position and velocity, ``phi``
  the cone's half-angle to the protected radius) is negative while the relative velocity points into the
  cone, so it looks ahead along the whole relative trajectory; ``dh/dt + alpha h >= 0`` is linear in the
  aircraft's own (turn rate, acceleration), with the neighbour assumed not to accelerate. A small vectorised
  solve picks, on a grid of admissible commands plus the proposed one, the closest (turns weighted above
  speed changes) that satisfies every neighbour's constraint, or the safest when none does. At the speed
  limits a command that the dynamics would saturate counts as zero acceleration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.config import EnvConfig
from ..sim.column_sum import column_sum
from ..sim.observation import EntityGeometry

LAYERS = ("none", "mvp", "cbf")


@dataclass(frozen=True)
class Sensed:
    """What each aircraft ``i`` senses of the other aircraft, over its ``kk`` graph-node slots (``(M, kk)``, rows
    ``i`` flat, ``M = B N``; :class:`~corridorsb3.sim.observation.EntityGeometry`): ``dx, dy`` the slot's entity
    relative to ``i`` (m), ``dvx, dvy`` its relative velocity (m/s; a goal's is minus the ego's), ``mask`` where
    the slot holds a sensed aircraft (not a goal, not padding), and ``cols`` ``(M, kk)`` that aircraft's index in
    its episode (``N`` where the slot holds none). Also ``(M,)`` own heading and speed, and ``n_agents``."""

    dx: np.ndarray
    dy: np.ndarray
    dvx: np.ndarray
    dvy: np.ndarray
    mask: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    cols: np.ndarray | None = None
    n_agents: int = 0


def sensed_of(geometry: EntityGeometry, n_agents: int, heading: np.ndarray, speed: np.ndarray) -> Sensed:
    """:class:`Sensed` from the sensed set of a fleet's snapshot (``geometry``), ``(M,)`` headings and speeds."""
    m, n = heading.shape[0], n_agents
    vx, vy = speed * np.cos(heading), speed * np.sin(heading)
    aircraft = geometry.order < n
    mask = geometry.valid & aircraft
    j = (np.arange(m) // n * n)[:, None] + np.where(aircraft, geometry.order, 0)   # the slot's row, if an aircraft
    ox = np.where(aircraft, vx[j], 0.0)
    oy = np.where(aircraft, vy[j], 0.0)
    return Sensed(dx=geometry.dx, dy=geometry.dy, dvx=ox - vx[:, None], dvy=oy - vy[:, None], mask=mask,
                  heading=heading, speed=speed, cols=np.where(mask, geometry.order, n), n_agents=n)


def neighbour_sum(terms: np.ndarray, sensed: Sensed) -> np.ndarray:
    """``(M,)`` the sum over each row's slots of ``terms`` ``(M, kk)`` (zero where the slot is not a sensed
    aircraft), with the bits of the same terms laid out over the episode's ``N`` aircraft columns and summed
    (what the layers did when ``Sensed`` was ``(M, N)``): ``np.sum`` adds a row's columns in an order of its own
    (pairwise, by column), so the bits depend on where the terms lie.

    Rows with at most two nonzero terms are summed over the slots: zeros change nothing and two terms commute.
    Rows with more follow numpy's order over their columns (:func:`~corridorsb3.sim.column_sum.column_sum`).
    """
    out = terms.sum(axis=1)
    if sensed.cols is None:   # a hand-built Sensed: the slots are the columns
        return out
    many = np.flatnonzero((terms != 0).sum(axis=1) > 2)
    if many.size:
        out[many] = column_sum(np.where(sensed.mask[many], terms[many], 0.0), sensed.cols[many], sensed.n_agents)
    return out


def _to_physical(u: np.ndarray, config: EnvConfig) -> tuple[np.ndarray, np.ndarray]:
    ac = config.aircraft
    u = np.clip(u, -1.0, 1.0)
    return u[..., 0] * ac.omega_max_radps, ac.a_min_mps2 + 0.5 * (u[..., 1] + 1.0) * (ac.a_max_mps2 - ac.a_min_mps2)


def _to_normalised(omega: np.ndarray, accel: np.ndarray, config: EnvConfig) -> np.ndarray:
    ac = config.aircraft
    u0 = omega / ac.omega_max_radps
    u1 = 2.0 * (accel - ac.a_min_mps2) / (ac.a_max_mps2 - ac.a_min_mps2) - 1.0
    return np.clip(np.stack([u0, u1], axis=-1), -1.0, 1.0)


class Layer:
    """Base of the deconfliction layers: :meth:`__call__` maps proposed actions to flown ones."""

    name = "none"

    def __call__(self, config: EnvConfig, sensed: Sensed, proposed: np.ndarray,
                 active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M, 2)`` proposed normalised actions -> flown ``(M, 2)`` and intervened ``(M,)`` (only for active
        rows; inactive ones pass through)."""
        flown = np.clip(np.asarray(proposed, dtype=float), -1.0, 1.0)
        return flown, np.zeros(flown.shape[0], dtype=bool)


@dataclass
class MVP(Layer):
    """Modified Voltage Potential on state-based conflicts (see the module docstring).

    :param lookahead_s: conflicts are predicted this far ahead.
    :param margin: protected radius over the separation minimum.
    :param cross_track_gain: share of MVP's cross-track velocity change that is flown as a turn.
    """

    lookahead_s: float = 60.0
    margin: float = 1.15
    cross_track_gain: float = 0.3
    name = "mvp"

    def __call__(self, config, sensed, proposed, active):
        flown, _ = Layer.__call__(self, config, sensed, proposed, active)
        r = self.margin * config.separation_m
        dx, dy, dvx, dvy = sensed.dx, sensed.dy, sensed.dvx, sensed.dvy
        dv2 = dvx * dvx + dvy * dvy
        t_cpa = np.clip(-(dx * dvx + dy * dvy) / np.maximum(dv2, 1e-9), 0.0, self.lookahead_s)
        # At the CPA, own relative to the intruder: away from it is where the potential pushes.
        ex, ey = -(dx + dvx * t_cpa), -(dy + dvy * t_cpa)
        d_cpa = np.hypot(ex, ey)
        conflict = sensed.mask & (d_cpa < r)
        # A CPA right on top of the intruder has no direction: push to the left of the relative velocity.
        tiny = d_cpa < 1.0
        ex = np.where(tiny, -dvy, ex)
        ey = np.where(tiny, dvx, ey)
        norm = np.maximum(np.hypot(ex, ey), 1e-9)
        scale = np.where(conflict, 0.5 * (r - d_cpa) / (np.maximum(t_cpa, config.dt_s) * norm), 0.0)
        wx, wy = neighbour_sum(scale * ex, sensed), neighbour_sum(scale * ey, sensed)   # (M,) velocity change
        c, s = np.cos(sensed.heading), np.sin(sensed.heading)
        along, cross = wx * c + wy * s, wy * c - wx * s
        omega, accel = _to_physical(flown, config)
        need_a = along / config.dt_s
        accel_f = np.where(along < 0, np.minimum(accel, need_a), np.maximum(accel, need_a))
        turn = self.cross_track_gain * np.arctan2(cross, np.maximum(sensed.speed, 1.0)) / config.dt_s
        omega_f = omega + turn
        hit = conflict.any(axis=1) & active
        out = np.where(hit[:, None], _to_normalised(omega_f, accel_f, config), flown)
        return out, hit & (np.abs(out - flown).max(axis=1) > 1e-9)


@dataclass
class CBF(Layer):
    """Collision-cone control barrier function with a small vectorised solve (see the module docstring).

    :param alpha: class-K gain of ``dh/dt + alpha h >= 0``, 1/s.
    :param margin: protected radius over the separation minimum.
    :param lookahead_s: neighbours whose closest approach lies further ahead are left to the policy.
    :param grid: candidate commands per axis of the normalised action box.
    :param turn_weight: cost of a turn-rate change relative to an acceleration change (both normalised).
    """

    alpha: float = 1.0
    margin: float = 1.1
    lookahead_s: float = 60.0
    grid: int = 9
    turn_weight: float = 20.0
    name = "cbf"

    def __call__(self, config, sensed, proposed, active):
        flown, _ = Layer.__call__(self, config, sensed, proposed, active)
        ac = config.aircraft
        r = self.margin * config.separation_m
        px, py, vx, vy = sensed.dx, sensed.dy, sensed.dvx, sensed.dvy              # (M, kk)
        dist = np.hypot(px, py)
        vnorm = np.maximum(np.hypot(vx, vy), 1e-6)
        pv = px * vx + py * vy
        t_cpa = -pv / np.maximum(vnorm ** 2, 1e-9)
        near = sensed.mask & ((t_cpa <= self.lookahead_s) | (dist < r))
        root = np.sqrt(np.maximum(dist * dist - r * r, 0.0))
        h = pv + vnorm * root
        safe_root = np.maximum(root, 1e-6)
        c0 = vnorm ** 2 + vnorm * pv / safe_root
        gx, gy = px + vx * root / vnorm, py + vy * root / vnorm
        c, s = np.cos(sensed.heading), np.sin(sensed.heading)
        ge = gx * c[:, None] + gy * s[:, None]                                      # g . e_heading
        gn = -gx * s[:, None] + gy * c[:, None]                                     # g . n_heading
        # Candidates: a grid of the action box, and the proposed action first.
        axis = np.linspace(-1.0, 1.0, self.grid)
        box = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)   # (K, 2)
        cand = np.concatenate([flown[:, None, :], np.broadcast_to(box, (flown.shape[0], *box.shape))], axis=1)
        omega, accel = _to_physical(cand, config)                                    # (M, K+1)
        v = sensed.speed[:, None]
        accel = np.where(((v <= ac.v_min_mps + 1e-6) & (accel < 0)) | ((v >= ac.v_max_mps - 1e-6) & (accel > 0)),
                         0.0, accel)
        # margin_ij(u) = c0 + alpha h - (a (g.e) + omega v (g.n)) >= 0, for every sensed neighbour j.
        slack = (c0 + self.alpha * h)[:, None, :] - (accel[..., None] * ge[:, None, :]
                                                     + (omega * v)[..., None] * gn[:, None, :])
        slack = np.where(near[:, None, :], slack, np.inf)
        worst = slack.min(axis=2)                                                    # (M, K+1)
        ok = worst >= 0.0
        du = cand - flown[:, None, :]
        cost = self.turn_weight * du[..., 0] ** 2 + du[..., 1] ** 2
        cost = np.where(ok, cost, np.inf)
        best = np.argmin(cost, axis=1)
        none_ok = ~ok.any(axis=1)
        best = np.where(none_ok, np.argmax(worst, axis=1), best)
        out = cand[np.arange(cand.shape[0]), best]
        hit = active & (best != 0)
        out = np.where(hit[:, None], out, flown)
        return out, hit


def make_layer(name: str) -> Layer:
    """The layer called ``name`` (one of :data:`LAYERS`) with its documented defaults."""
    if name not in LAYERS:
        raise ValueError(f"unknown deconfliction layer {name!r}; valid: {', '.join(LAYERS)}")
    return {"none": Layer, "mvp": MVP, "cbf": CBF}[name]()


def filter_fleet(layer: Layer, fleet, proposed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply ``layer`` to the aircraft that a :class:`~corridorsb3.sim.engine.Fleet`'s next step moves
    (:attr:`~corridorsb3.sim.engine.Fleet.flying`): ``(M, 2)`` -> flown, intervened."""
    if type(layer) is Layer:  # the identity: nothing to sense
        return Layer.__call__(layer, fleet.config, None, proposed, fleet.flying)
    if not fleet.type_table.one_type:
        # Their geometry (turn radius, braking) is one type's: a light aircraft would be resolved as a paper one.
        raise ValueError(f"the {layer.name} layer resolves conflicts with one aircraft type's limits (`aircraft`); "
                         "this fleet flies others (aircraft_mix or an inflow's aircraft): fly it without a layer, "
                         "or one type with --aircraft")
    sensed = sensed_of(fleet.snapshot.geometry, fleet.n_agents, fleet.heading, fleet.speed)
    return layer(fleet.config, sensed, proposed, fleet.flying)
