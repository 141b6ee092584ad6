"""What an observation tells an aircraft of its own situation in its corridor's frame, decoded once (through the
observation codec) for the baseline controllers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.aircraft_types import AircraftLimits
from ..sim.config import EnvConfig
from ..sim.codec import ObservationCodec
from ..sim.observation import ObservationLayout


@dataclass
class CorridorView:
    """Observations ``(B, size)`` decoded into the frame of each aircraft's current corridor (x = s along the
    axis from the entrance, y = lat to the left), in m, rad and m/s. ``K`` is the number of graph nodes.

    :param length: ``(B,)`` the corridor's length; ``width`` its width.
    :param s: ``(B,)`` the aircraft's along-axis coordinate; ``lat`` its offset; ``psi`` its heading.
    :param phase: ``(B,)`` int in {1, 2, 3}; ``final``: the corridor is the route's last.
    :param v: ``(B,)`` speed.
    :param goal: ``(B, 2)`` the goal in the body frame, as observed (scaled).
    :param nodes: ``(B, K, F)`` the graph nodes; ``rel``: ``(B, K, 2)`` their positions, body frame, m.
    :param aircraft: ``(B, K)`` the node is a sensed aircraft.
    :param s_j: ``(B, K)`` the nodes' along-axis coordinates in this aircraft's corridor frame; ``lat_j`` offsets.
    :param rel_vel: ``(B, K, 2)`` the nodes' velocities, body frame, m/s.
    :param limits: each aircraft's own limits, ``(B,)`` arrays (layout 3 observes them; before it, the fleet's).
    :param route_ahead: ``(B, K)`` how far ahead on the route each node is, m (``None`` in layout 1).
    """

    length: np.ndarray
    width: np.ndarray
    s: np.ndarray
    lat: np.ndarray
    psi: np.ndarray
    phase: np.ndarray
    final: np.ndarray
    v: np.ndarray
    goal: np.ndarray
    nodes: np.ndarray
    rel: np.ndarray
    aircraft: np.ndarray
    s_j: np.ndarray
    lat_j: np.ndarray
    rel_vel: np.ndarray
    route_ahead: np.ndarray | None
    limits: AircraftLimits

    @classmethod
    def of(cls, obs: np.ndarray, config: EnvConfig, layout: ObservationLayout) -> "CorridorView":
        d = ObservationCodec(config, layout).decode(obs)
        s, lat, psi, rel = d.s_m, d.lat_m, d.heading_error_rad, d.rel_pos_m
        c, sn = np.cos(psi)[:, None], np.sin(psi)[:, None]
        return cls(
            length=d.length_m, width=d.width_m, s=s, lat=lat, psi=psi, phase=d.phase, final=d.final, v=d.speed_mps,
            goal=d.goal, nodes=d.nodes, rel=rel, aircraft=d.aircraft,
            s_j=s[:, None] + rel[..., 0] * c - rel[..., 1] * sn, lat_j=lat[:, None] + rel[..., 0] * sn + rel[..., 1] * c,
            rel_vel=d.rel_vel_mps, route_ahead=d.route_ahead_m, limits=d.limits,
        )
