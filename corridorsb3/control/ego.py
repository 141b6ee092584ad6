"""What an observation tells an aircraft of its own situation, decoded once for the baseline controllers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.config import EnvConfig
from ..sim.observation import AGENT, ObservationLayout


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

    @classmethod
    def of(cls, obs: np.ndarray, config: EnvConfig, layout: ObservationLayout) -> "CorridorView":
        obs = np.atleast_2d(np.asarray(obs, dtype=float))
        es, ns = layout.ego_slices, layout.node_slices
        scale = config.observation.position_scale_m
        ac = config.aircraft
        ego, nodes, mask = layout.split(obs)
        length = ego[:, es["corridor_size"]][:, 0] * scale
        width = ego[:, es["corridor_size"]][:, 1] * scale
        s = ego[:, es["d_entrance"]][:, 0] * length
        lat = ego[:, es["d_center"]][:, 0] * width
        cos_e, sin_e = ego[:, es["heading_error"]].T
        psi = np.arctan2(sin_e, cos_e)
        speed = (ego[:, es["speed"]][:, 0] + 1.0) / 2.0
        rel = nodes[..., ns["rel_pos"]] * scale
        c, sn = np.cos(psi)[:, None], np.sin(psi)[:, None]
        return cls(
            length=length, width=width, s=s, lat=lat, psi=psi,
            phase=np.argmax(ego[:, es["phase"]], axis=1) + 1, final=ego[:, es["final_leg"]][:, 0] > 0.5,
            v=ac.v_min_mps + speed * (ac.v_max_mps - ac.v_min_mps), goal=ego[:, es["goal"]], nodes=nodes, rel=rel,
            aircraft=(mask > 0.5) & (nodes[..., ns["entity_type"]][..., AGENT] > 0.5),
            s_j=s[:, None] + rel[..., 0] * c - rel[..., 1] * sn, lat_j=lat[:, None] + rel[..., 0] * sn + rel[..., 1] * c,
        )
