"""The global state: every aircraft slot of an episode and the goals' metering clocks, in one fixed-size vector.

It is PettingZoo's ``state()`` (for centralised critics, MAPPO and the libraries that wrap PettingZoo) and the
training vector's batched counterpart (:meth:`corridorsb3.sim.engine.Fleet.state`). Positions and headings are in
the frame of the layout's first corridor (origin at its entrance, x along its axis), so rotating or
translating the whole scene leaves the state unchanged, as it leaves the observations.

Layout, for ``N`` aircraft slots, ``C`` corridors and ``G`` goals: ``N`` slots of :data:`SLOT_FEATURES` (a slot
whose aircraft arrived is all zeros, ``active`` included), then ``G`` metering clocks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import EnvConfig
from .geometry import CHEADING, CX, CY, clamp
from .observation import feature_slices

#: Per aircraft slot, in order, with widths (``C`` is the number of corridors).
SLOT_FEATURES: tuple[tuple[str, str], ...] = (
    ("position", "2"),        # x, y in the first corridor's frame, / position_scale_m
    ("heading", "2"),         # cos, sin of heading - first corridor's axis
    ("speed", "1"),           # (v - v_min) / (v_max - v_min) * 2 - 1
    ("phase", "3"),           # one-hot of phase 1, 2, 3
    ("corridor", "C"),        # one-hot of the current corridor
    ("active", "1"),          # 1 while the aircraft flies, 0 once it arrived
)


@dataclass(frozen=True)
class StateLayout:
    """Where everything lies in the state vector of length ``size``."""

    n_agents: int
    n_corridors: int
    n_goals: int

    @property
    def slot_slices(self) -> dict[str, slice]:
        """Named slices into one slot's ``slot_dim`` features."""
        out, start = {}, 0
        for name, width in SLOT_FEATURES:
            w = self.n_corridors if width == "C" else int(width)
            out[name] = slice(start, start + w)
            start += w
        return out

    @property
    def slot_dim(self) -> int:
        return 9 + self.n_corridors

    @property
    def slots(self) -> slice:
        return slice(0, self.n_agents * self.slot_dim)

    @property
    def metering(self) -> slice:
        """The goals' clocks: time until each goal accepts its next arrival, over the metering interval."""
        return slice(self.slots.stop, self.slots.stop + self.n_goals)

    @property
    def size(self) -> int:
        return self.metering.stop


def build_state(config: EnvConfig, layout: StateLayout, corridors: np.ndarray, pos: np.ndarray,
                heading: np.ndarray, speed: np.ndarray, phase: np.ndarray, corridor: np.ndarray,
                active: np.ndarray, metering_wait: np.ndarray) -> np.ndarray:
    """States ``(B, layout.size)`` float32 of ``B`` episodes.

    :param corridors: ``(C, 5)`` corridor array.
    :param pos: ``(B * N, 2)`` m; ``heading``, ``speed``, ``phase``, ``corridor``, ``active``: ``(B * N,)``.
    :param metering_wait: ``(B, G)`` in [0, 1].
    """
    ac, oc = config.aircraft, config.observation
    m = pos.shape[0]
    b = m // layout.n_agents
    x0, y0, h0 = corridors[0, CX], corridors[0, CY], corridors[0, CHEADING]
    c, s = np.cos(h0), np.sin(h0)
    rx, ry = pos[:, 0] - x0, pos[:, 1] - y0
    sl = layout.slot_slices
    slot = np.zeros((m, layout.slot_dim))
    slot[:, sl["position"]] = np.stack([rx * c + ry * s, ry * c - rx * s], axis=1) / oc.position_scale_m
    slot[:, sl["heading"]] = np.stack([np.cos(heading - h0), np.sin(heading - h0)], axis=1)
    slot[:, sl["speed"].start] = 2.0 * (speed - ac.v_min_mps) / (ac.v_max_mps - ac.v_min_mps) - 1.0
    slot[np.arange(m), sl["phase"].start + phase - 1] = 1.0
    slot[np.arange(m), sl["corridor"].start + corridor] = 1.0
    slot[:, sl["active"].start] = 1.0
    slot *= active[:, None]
    out = np.concatenate([slot.reshape(b, -1), metering_wait], axis=1)
    clamp(out, -oc.clip, oc.clip, out=out)
    return out.astype(np.float32)


#: Per aircraft of the episode, what the centralised critic sees relative to the ego (the ego included, flagged).
CRITIC_FEATURES: tuple[tuple[str, int], ...] = (
    ("rel_pos", 2),           # ego body frame, / position_scale_m
    ("rel_vel", 2),           # ego body frame, / v_max
    ("rel_target", 2),        # the aircraft's goal (or current exit), ego body frame, / position_scale_m
    ("route_ahead", 1),       # (its route progress - ego's) / position_scale_m
    ("phase", 3),             # one-hot of phase 1, 2, 3
    ("metering_wait", 1),     # its goal's clock, as in its own observation
    ("is_ego", 1),
)
CRITIC_SLICES = feature_slices(CRITIC_FEATURES)
CRITIC_DIM = sum(w for _, w in CRITIC_FEATURES)


@dataclass(frozen=True)
class CriticLayout:
    """The block a centralised critic sees after an aircraft's local observation (training only).

    ``slots`` aircraft rows of :data:`CRITIC_FEATURES` (``(slots, CRITIC_DIM)``, flattened), then a mask
    ``(slots,)``: 1 for an aircraft of the episode that still flies. Rows beyond the episode's aircraft are
    zero padding, so one block size serves every fleet size up to ``slots``.
    """

    slots: int

    @property
    def rows(self) -> slice:
        return slice(0, self.slots * CRITIC_DIM)

    @property
    def mask(self) -> slice:
        return slice(self.rows.stop, self.rows.stop + self.slots)

    @property
    def size(self) -> int:
        return self.mask.stop


def build_critic_block(config: EnvConfig, layout: CriticLayout, n_agents: int, pos: np.ndarray,
                       heading: np.ndarray, speed: np.ndarray, phase: np.ndarray, active: np.ndarray,
                       target: np.ndarray, progress: np.ndarray, metering_wait: np.ndarray) -> np.ndarray:
    """Critic blocks ``(B * N, layout.size)`` float32: for every aircraft, every aircraft of its episode
    relative to it. An arrived aircraft's own block is zeros (it is frozen; its value is not used). Dense by
    design (a centralised critic sees the whole episode): ``O(B N^2)``, for training only.

    :param pos: ``(B * N, 2)`` m; the other arrays ``(B * N,)`` or ``(B * N, 2)`` (``target``), in the order of
        :class:`~corridorsb3.sim.engine.Fleet`'s rows.
    """
    n = n_agents
    if n > layout.slots:
        raise ValueError(f"{n} aircraft per episode do not fit a critic block of {layout.slots} slots")
    ac, oc = config.aircraft, config.observation
    m = pos.shape[0]
    b = m // n
    inv_scale = 1.0 / oc.position_scale_m
    p = pos.reshape(b, 1, n, 2) - pos.reshape(b, n, 1, 2)                      # (B, ego, other, 2)
    vel = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    v = vel.reshape(b, 1, n, 2) - vel.reshape(b, n, 1, 2)
    t = target.reshape(b, 1, n, 2) - pos.reshape(b, n, 1, 2)
    c = np.cos(heading).reshape(b, n, 1, 1)
    s = np.sin(heading).reshape(b, n, 1, 1)
    world = np.stack([p, v, t], axis=3)                                        # (B, n, n, 3, 2)
    bx = c * world[..., 0] + s * world[..., 1]
    by = c * world[..., 1] - s * world[..., 0]
    scale = np.array([inv_scale, 1.0 / ac.v_max_mps, inv_scale])
    sl = CRITIC_SLICES
    rows = np.zeros((b, n, layout.slots, CRITIC_DIM))
    for k, name in enumerate(("rel_pos", "rel_vel", "rel_target")):
        rows[:, :, :n, sl[name].start] = bx[..., k] * scale[k]
        rows[:, :, :n, sl[name].start + 1] = by[..., k] * scale[k]
    prog = progress.reshape(b, n)
    rows[:, :, :n, sl["route_ahead"].start] = (prog[:, None, :] - prog[:, :, None]) * inv_scale
    ph = np.zeros((b, n, 3))
    np.put_along_axis(ph, (phase.reshape(b, n, 1) - 1), 1.0, axis=2)
    rows[:, :, :n, sl["phase"]] = ph[:, None, :, :]
    rows[:, :, :n, sl["metering_wait"].start] = metering_wait.reshape(b, 1, n)
    rows[:, :, :n, sl["is_ego"].start] = np.eye(n)
    flying = active.reshape(b, n)
    mask = np.zeros((b, n, layout.slots))
    mask[:, :, :n] = flying[:, None, :]
    rows *= mask[..., None]
    out = np.concatenate([rows.reshape(m, -1), mask.reshape(m, -1)], axis=1) * active[:, None]
    clamp(out, -oc.clip, oc.clip, out=out)
    return out.astype(np.float32)
