"""The global state: every aircraft slot of an episode and the goals' metering clocks, in one fixed-size vector.

It is PettingZoo's ``state()`` (for centralised critics, MAPPO and the libraries that wrap PettingZoo) and the
training vector's batched counterpart (:meth:`corridorsb3.engine.Fleet.state`). Positions and headings are in
the frame of the layout's first corridor (origin at its entrance, x along its axis), so rotating or
translating the whole scene leaves the state unchanged, as it leaves the observations.

Layout, for ``N`` aircraft slots, ``C`` corridors and ``G`` goals: ``N`` slots of :data:`SLOT_FEATURES` (a slot
whose aircraft arrived is all zeros, ``active`` included), then ``G`` metering clocks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import EnvConfig
from .geometry import CHEADING, CX, CY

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
    np.clip(out, -oc.clip, oc.clip, out=out)
    return out.astype(np.float32)
