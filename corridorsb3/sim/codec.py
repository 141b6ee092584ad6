"""The observation codec: :meth:`ObservationCodec.encode` builds what an aircraft senses
(:func:`~corridorsb3.sim.observation.build_observations`), :meth:`ObservationCodec.decode` reads it back in SI
units. The baseline controllers, the training callbacks and imitation read observations only through it, so the
scales and feature positions live in one place.

Rows of a vector's observation may be longer than ``layout.size``: the actor's local part comes first, a
centralised critic's extra view after it (:meth:`ObservationCodec.local`, :meth:`ObservationCodec.critic_view`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .aircraft_types import AircraftLimits
from .config import EnvConfig
from .observation import (AGENT, LIMIT_REF_MPS, LIMIT_REF_MPS2, LIMIT_REF_RADPS, FleetState, ObservationLayout,
                          build_observations)


@dataclass(frozen=True)
class Decoded:
    """Observations ``(B, size)`` read back; ``K`` is the number of graph nodes. Lengths in m, speeds in m/s,
    angles in rad, body frame x forward and y to the left.

    :param speed_mps: ``(B,)``.
    :param goal: ``(B, 2)`` the goal in the body frame, as observed (scaled by ``position_scale_m``); layout 3
        observes it on the final leg only (``nan`` elsewhere).
    :param neighbours_m: ``(B, 2, 2)`` the two nearest aircraft, body frame; ``neighbour_present`` ``(B, 2)``.
    :param length_m: ``(B,)`` the current corridor's length; ``width_m`` its width.
    :param s_m: ``(B,)`` along the axis from the entrance; ``lat_m`` the offset, positive to the left.
    :param heading_error_rad: ``(B,)`` heading minus the corridor's axis.
    :param phase: ``(B,)`` int in {1, 2, 3}; ``final``: the corridor is the route's last.
    :param done: ``(B,)`` the aircraft has finished (the vector's frozen rows).
    :param nodes: ``(B, K, F)`` the graph nodes as observed; ``mask`` ``(B, K)`` a real node.
    :param rel_pos_m: ``(B, K, 2)`` the nodes' positions, body frame; ``rel_vel_mps`` their velocities.
    :param aircraft: ``(B, K)`` the node is a sensed aircraft.
    :param route_ahead_m: ``(B, K)`` how far ahead on the route each node is (layouts 2-3; ``None`` in layout 1).
    :param limits: each aircraft's own limits (layout 3 observes them; before it, ``config.aircraft``'s).
    :param next_gate: ``(B, 2)`` the next gate, body frame, scaled as ``goal`` (layout 3; ``None`` before it);
        ``next_turn_rad`` ``(B,)`` the turn there, ``route_left_m`` ``(B,)`` the route still to fly.
    """

    speed_mps: np.ndarray
    goal: np.ndarray
    neighbours_m: np.ndarray
    neighbour_present: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray
    s_m: np.ndarray
    lat_m: np.ndarray
    heading_error_rad: np.ndarray
    phase: np.ndarray
    final: np.ndarray
    done: np.ndarray
    nodes: np.ndarray
    mask: np.ndarray
    rel_pos_m: np.ndarray
    rel_vel_mps: np.ndarray
    aircraft: np.ndarray
    route_ahead_m: np.ndarray | None
    limits: AircraftLimits
    next_gate: np.ndarray | None = None
    next_turn_rad: np.ndarray | None = None
    route_left_m: np.ndarray | None = None


@dataclass(frozen=True)
class ObservationCodec:
    """Encode and decode the observations of one configuration and layout.

    :param config: the env's configuration (scales, aircraft limits).
    :param layout: the observation layout.
    """

    config: EnvConfig
    layout: ObservationLayout

    def encode(self, corridors: np.ndarray, goals: np.ndarray, state: FleetState) -> np.ndarray:
        """``(N, layout.size)`` float32 (:func:`~corridorsb3.sim.observation.build_observations`)."""
        return build_observations(self.config, self.layout, corridors, goals, state)

    def local(self, obs: np.ndarray) -> np.ndarray:
        """``(..., layout.size)``: the actor's own part of a row (what its aircraft senses)."""
        return obs[..., :self.layout.size]

    def critic_view(self, obs: np.ndarray) -> np.ndarray:
        """``(..., extra)``: what follows the local part in a centralised critic's row (empty without one)."""
        return obs[..., self.layout.size:]

    def flying(self, obs: np.ndarray) -> np.ndarray:
        """``(...,)`` bool: the rows of aircraft still flying (a finished one carries the done flag)."""
        return obs[..., self.layout.ego_slices["done"].start] < 0.5

    def neighbours_m(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``((..., 2), (...,))``: the nearest sensed aircraft, body frame in m, and whether there is one."""
        es = self.layout.ego_slices
        near = obs[..., es["neighbours"].start:es["neighbours"].start + 2] * self.config.observation.position_scale_m
        return near, obs[..., es["neighbour_present"].start] > 0.5

    def decode(self, obs: np.ndarray) -> Decoded:
        """Observations ``(B, size)`` (or one ``(size,)``) read back in SI units."""
        obs = np.atleast_2d(np.asarray(obs, dtype=float))
        es, ns = self.layout.ego_slices, self.layout.node_slices
        scale = self.config.observation.position_scale_m
        ac = self.config.aircraft
        ego, nodes, mask = self.layout.split(obs)
        length = ego[:, es["corridor_size"]][:, 0] * scale
        width = ego[:, es["corridor_size"]][:, 1] * scale
        cos_e, sin_e = ego[:, es["heading_error"]].T
        speed = (ego[:, es["speed"]][:, 0] + 1.0) / 2.0
        ahead = {}
        if "limits" in es:
            lim = ego[:, es["limits"]]
            # A finished aircraft's row is zeros but its done flag: it keeps the fleet's limits, not zeros.
            done = (ego[:, es["done"]] > 0.5)[:, 0]
            limits = AircraftLimits(*(np.where(done, getattr(ac, name), col * ref) for name, col, ref in (
                ("v_min_mps", lim[:, 0], LIMIT_REF_MPS), ("v_max_mps", lim[:, 1], LIMIT_REF_MPS),
                ("a_min_mps2", lim[:, 3], LIMIT_REF_MPS2), ("a_max_mps2", lim[:, 4], LIMIT_REF_MPS2),
                ("omega_max_radps", lim[:, 2], LIMIT_REF_RADPS))))
            gate = ego[:, es["next_gate"]]
            left = ego[:, es["route_left"]][:, 0]
            ahead = dict(next_gate=gate, next_turn_rad=np.arctan2(ego[:, es["next_turn"].start + 1],
                                                                  ego[:, es["next_turn"].start]),
                         route_left_m=scale * left / np.maximum(1.0 - left, 1e-12))
            # On the final leg the next gate is the goal: what the older layouts' goal feature gave there.
            goal = np.where((ego[:, es["final_leg"]] > 0.5), gate, np.nan)
        else:
            limits = AircraftLimits.uniform(ac, len(obs))
            goal = ego[:, es["goal"]]
        return Decoded(
            speed_mps=limits.v_min_mps + speed * (limits.v_max_mps - limits.v_min_mps), goal=goal,
            neighbours_m=ego[:, es["neighbours"]].reshape(-1, 2, 2) * scale,
            neighbour_present=ego[:, es["neighbour_present"]] > 0.5,
            length_m=length, width_m=width, s_m=ego[:, es["d_entrance"]][:, 0] * length,
            lat_m=ego[:, es["d_center"]][:, 0] * width, heading_error_rad=np.arctan2(sin_e, cos_e),
            phase=np.argmax(ego[:, es["phase"]], axis=1) + 1, final=ego[:, es["final_leg"]][:, 0] > 0.5,
            done=ego[:, es["done"]][:, 0] > 0.5, nodes=nodes, mask=mask > 0.5,
            rel_pos_m=nodes[..., ns["rel_pos"]] * scale, rel_vel_mps=nodes[..., ns["rel_vel"]] * ac.v_max_mps,
            aircraft=(mask > 0.5) & (nodes[..., ns["entity_type"]][..., AGENT] > 0.5),
            route_ahead_m=nodes[..., ns["route_ahead"]][..., 0] * scale if "route_ahead" in ns else None,
            limits=limits, **ahead,
        )
