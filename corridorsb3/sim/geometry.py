"""Plane geometry of corridors and goals. Positions are metres in a flat east-north frame."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np


#: Columns of the ``(C, 5)`` corridor array (:meth:`Corridor.as_array`, ``Layout.corridor_array``).
CX, CY, CHEADING, CLENGTH, CWIDTH = range(5)


def wrap_angle(angle_rad: np.ndarray | float) -> np.ndarray | float:
    """Wrap to ``[-pi, pi)``."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi


def rotate(vectors: np.ndarray, angle_rad: np.ndarray | float) -> np.ndarray:
    """Rotate 2-vectors ``(..., 2)`` counter-clockwise by ``angle_rad`` (broadcast over the leading axes)."""
    c = np.cos(angle_rad)
    s = np.sin(angle_rad)
    x = vectors[..., 0]
    y = vectors[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


@dataclass(frozen=True)
class Corridor:
    """A rectangular corridor.

    :param entrance_x_m: x of the entrance gate's centre.
    :param entrance_y_m: y of the entrance gate's centre.
    :param heading_rad: direction of its axis, from entrance to exit (0 = east, pi/2 = north).
    :param length_m: L, along the axis.
    :param width_m: w, across the axis.
    """

    entrance_x_m: float
    entrance_y_m: float
    heading_rad: float
    length_m: float
    width_m: float = 600.0

    def __post_init__(self) -> None:
        if not np.isfinite([self.entrance_x_m, self.entrance_y_m, self.heading_rad, self.length_m,
                            self.width_m]).all():
            raise ValueError("a corridor's position, heading, length_m and width_m must be finite")
        if self.length_m <= 0 or self.width_m <= 0:
            raise ValueError("corridor length_m and width_m must be positive")

    @property
    def entrance(self) -> np.ndarray:
        return np.array([self.entrance_x_m, self.entrance_y_m])

    @property
    def axis(self) -> np.ndarray:
        """Unit vector from entrance to exit."""
        return np.array([np.cos(self.heading_rad), np.sin(self.heading_rad)])

    @property
    def exit(self) -> np.ndarray:
        return self.entrance + self.length_m * self.axis

    def as_array(self) -> np.ndarray:
        """``[entrance x, entrance y, heading, length, width]``, as stored in trajectory files."""
        return np.array(
            [self.entrance_x_m, self.entrance_y_m, self.heading_rad, self.length_m, self.width_m]
        )

    def corners(self) -> np.ndarray:
        """The rectangle's four corners ``(4, 2)``, counter-clockwise from the entrance's right."""
        normal = np.array([-self.axis[1], self.axis[0]])
        half = 0.5 * self.width_m * normal
        e, x = self.entrance, self.exit
        return np.stack([e - half, x - half, x + half, e + half])

    def transformed(self, angle_rad: float, offset_m: np.ndarray) -> "Corridor":
        """The same corridor after rotating the plane by ``angle_rad`` about the origin, then translating."""
        e = rotate(self.entrance, angle_rad) + np.asarray(offset_m, dtype=float)
        return Corridor(float(e[0]), float(e[1]), float(wrap_angle(self.heading_rad + angle_rad)),
                        self.length_m, self.width_m)


def corridor_frame(corridors: np.ndarray, index: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Along-axis ``s`` and lateral ``lat`` coordinates of positions in their corridors' frames.

    :param corridors: ``(C, 5)`` corridor array (see :meth:`Corridor.as_array`).
    :param index: ``(N,)`` corridor index per position.
    :param pos: ``(N, 2)`` positions in m.
    :return: ``s`` (0 at the entrance, L at the exit) and ``lat`` (positive to the left of the axis), in m.
    """
    return frame_of_rows(corridors[index], pos)


def frame_of_rows(rows: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`corridor_frame` with the corridor rows ``(N, 5)`` already gathered, one per position."""
    rx, ry = pos[:, 0] - rows[:, CX], pos[:, 1] - rows[:, CY]
    cos_h, sin_h = np.cos(rows[:, CHEADING]), np.sin(rows[:, CHEADING])
    return rx * cos_h + ry * sin_h, ry * cos_h - rx * sin_h


def clamp(x: np.ndarray, lo: float, hi: float, out: np.ndarray | None = None) -> np.ndarray:
    """``np.clip`` as two ufunc calls: the same values, without its Python-level dispatch, which dominates on
    the engine's small arrays."""
    return np.minimum(np.maximum(x, lo, out=out), hi, out=out)


@functools.lru_cache(maxsize=64)
def not_self(n: int) -> np.ndarray:
    """``(n, n)`` read-only: False on the diagonal (an aircraft and itself), True elsewhere."""
    out = ~np.eye(n, dtype=bool)
    out.flags.writeable = False
    return out


def pairwise(pos: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Offsets and distances between the aircraft of each group: ``pos`` ``(..., N, 2)`` m and ``active``
    ``(..., N)`` give ``dx``, ``dy`` of ``j`` relative to ``i`` and ``dist`` ``(..., N, N)``, the distance
    being ``inf`` unless both are active and ``i != j``. The one home of the separation geometry (reward,
    metrics, rendering, plots)."""
    dx = pos[..., None, :, 0] - pos[..., :, None, 0]
    dy = pos[..., None, :, 1] - pos[..., :, None, 1]
    both = active[..., None, :] & active[..., :, None] & not_self(pos.shape[-2])
    return dx, dy, np.where(both, np.hypot(dx, dy), np.inf)


def gate_crossed(s_before: np.ndarray, s_after: np.ndarray, lat_before: np.ndarray, lat_after: np.ndarray,
                 gate_s: np.ndarray, half_width: np.ndarray) -> np.ndarray:
    """Whether a straight segment crosses the line ``s = gate_s`` forwards within ``|lat| <= half_width``.

    The lateral coordinate is interpolated at the crossing, so a fast aircraft cannot skip the gate.
    """
    forward = (s_before < gate_s) & (s_after >= gate_s)
    denom = np.where(forward, s_after - s_before, 1.0)
    frac = clamp((gate_s - s_before) / denom, 0.0, 1.0)
    lat_at = lat_before + frac * (lat_after - lat_before)
    return forward & (np.abs(lat_at) <= half_width)


def route_starts(corridors: np.ndarray, exits: np.ndarray, route: tuple[int, ...]) -> np.ndarray:
    """``(len(route),)`` route distance, m, from the first entrance to each corridor's entrance: the corridors'
    lengths plus the straight gaps from one exit to the next entrance.

    :param corridors: ``(C, 5)`` a layout's corridor array; ``exits`` ``(C, 2)`` their exits, m.
    """
    starts = np.zeros(len(route))
    for k in range(1, len(route)):
        prev, here = route[k - 1], route[k]
        starts[k] = starts[k - 1] + corridors[prev, CLENGTH] + np.hypot(*(corridors[here, :2] - exits[prev]))
    return starts
