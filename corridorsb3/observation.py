"""The observation vector: ego features, then ``K`` graph nodes, then the node mask.

Every position and velocity is relative and in the observing aircraft's body frame (x forward, y left), and the
heading is relative to the current corridor's axis by default, so rotating or translating the whole scene leaves
the observation unchanged. Its size depends on ``K`` only, never on the number of aircraft.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import EnvConfig
from .geometry import corridor_frame, to_body_frame

#: Bumped whenever the meaning or order of any feature changes; saved models record it.
OBS_LAYOUT_VERSION = 1

#: Ego features in order, with their widths. See the README for each one's definition.
EGO_FEATURES: tuple[tuple[str, int], ...] = (
    ("speed", 1),             # (v - v_min) / (v_max - v_min) * 2 - 1
    ("heading", 2),           # cos, sin of heading (corridor-relative, or global with heading_frame="global")
    ("goal", 2),              # goal position, body frame, / position_scale_m
    ("neighbours", 4),        # two nearest active aircraft, body frame, / position_scale_m
    ("neighbour_present", 2),
    ("d_entrance", 1),        # s / L
    ("d_exit", 1),            # (L - s) / L
    ("d_center", 1),          # lateral offset / w (positive to the left of the axis)
    ("heading_error", 2),     # cos, sin of (heading - corridor axis)
    ("phase", 3),             # one-hot of phase 1, 2, 3
    ("corridor_size", 2),     # L, w / position_scale_m
    ("final_leg", 1),         # 1 when the current corridor is the last of the route
    ("metering_wait", 1),     # time until the goal accepts the next arrival / metering interval
    ("done", 1),              # 1 for a finished, frozen aircraft (seen only through the vector adapter)
)

#: Per-node features in order.
NODE_FEATURES: tuple[tuple[str, int], ...] = (
    ("rel_pos", 2),           # body frame, / position_scale_m
    ("rel_vel", 2),           # body frame, / v_max
    ("rel_goal", 2),          # the entity's goal (a goal's is itself), body frame, / position_scale_m
    ("entity_type", 2),       # one-hot: aircraft, goal
)

AGENT, GOAL = 0, 1


def _slices(features: tuple[tuple[str, int], ...], start: int = 0) -> dict[str, slice]:
    out = {}
    for name, width in features:
        out[name] = slice(start, start + width)
        start += width
    return out


@dataclass(frozen=True)
class ObservationLayout:
    """Where everything lies in the flat observation of length ``size``.

    ``obs[ego]`` is ``(ego_dim,)``; ``obs[nodes].reshape(max_nodes, node_dim)`` are the graph nodes;
    ``obs[mask]`` is ``(max_nodes,)`` with 1 for a real node and 0 for padding.
    """

    max_nodes: int
    version: int = OBS_LAYOUT_VERSION

    @property
    def ego_dim(self) -> int:
        return sum(w for _, w in EGO_FEATURES)

    @property
    def node_dim(self) -> int:
        return sum(w for _, w in NODE_FEATURES)

    @property
    def ego(self) -> slice:
        return slice(0, self.ego_dim)

    @property
    def nodes(self) -> slice:
        return slice(self.ego_dim, self.ego_dim + self.max_nodes * self.node_dim)

    @property
    def mask(self) -> slice:
        return slice(self.nodes.stop, self.nodes.stop + self.max_nodes)

    @property
    def size(self) -> int:
        return self.mask.stop

    @property
    def ego_slices(self) -> dict[str, slice]:
        """Named slices into the ego part (and so into the whole vector, which starts with it)."""
        return _slices(EGO_FEATURES)

    @property
    def node_slices(self) -> dict[str, slice]:
        """Named slices into one node's ``node_dim`` features."""
        return _slices(NODE_FEATURES)

    def split(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(..., size)`` -> ego ``(..., ego_dim)``, nodes ``(..., K, node_dim)``, mask ``(..., K)``."""
        lead = obs.shape[:-1]
        return (obs[..., self.ego], obs[..., self.nodes].reshape(*lead, self.max_nodes, self.node_dim),
                obs[..., self.mask])

    def to_dict(self) -> dict:
        return {"version": self.version, "max_nodes": self.max_nodes, "ego_dim": self.ego_dim,
                "node_dim": self.node_dim, "size": self.size}


@dataclass
class FleetState:
    """What the observation needs of the fleet at one instant. Arrays are over all ``N`` aircraft."""

    pos: np.ndarray            # (N, 2) m
    heading: np.ndarray        # (N,) rad
    speed: np.ndarray          # (N,) m/s
    active: np.ndarray         # (N,) bool
    corridor: np.ndarray       # (N,) int, current corridor
    phase: np.ndarray          # (N,) int in {1, 2, 3}
    final_leg: np.ndarray      # (N,) bool
    target: np.ndarray         # (N, 2) m, the goal, or the current corridor's exit while the goal is unassigned
    metering_wait: np.ndarray  # (N,) in [0, 1]


def build_observations(config: EnvConfig, layout: ObservationLayout, corridors: np.ndarray, goals: np.ndarray,
                       state: FleetState) -> np.ndarray:
    """Observations ``(N, layout.size)`` float32 of every aircraft; an inactive one is zeros but its done flag.

    :param corridors: ``(C, 5)`` corridor array.
    :param goals: ``(G, 2)`` goal positions in m.
    """
    oc = config.observation
    ac = config.aircraft
    n = state.pos.shape[0]
    scale = oc.position_scale_m
    obs = np.zeros((n, layout.size), dtype=np.float64)
    es = layout.ego_slices
    obs[~state.active, es["done"]] = 1.0
    act = np.flatnonzero(state.active)
    if act.size == 0:
        return obs.astype(np.float32)
    pos, hdg = state.pos[act], state.heading[act]
    cor = corridors[state.corridor[act]]

    obs[act, es["speed"]] = (2.0 * (state.speed[act] - ac.v_min_mps) / (ac.v_max_mps - ac.v_min_mps) - 1.0)[:, None]
    rel_hdg = hdg - cor[:, 2]
    head = rel_hdg if oc.heading_frame == "corridor" else hdg
    obs[act, es["heading"]] = np.stack([np.cos(head), np.sin(head)], axis=-1)
    obs[act, es["heading_error"]] = np.stack([np.cos(rel_hdg), np.sin(rel_hdg)], axis=-1)
    obs[act, es["goal"]] = to_body_frame((state.target[act] - pos)[:, None, :], hdg)[:, 0, :] / scale

    s, lat = corridor_frame(corridors, state.corridor[act], pos)
    obs[act, es["d_entrance"]] = (s / cor[:, 3])[:, None]
    obs[act, es["d_exit"]] = ((cor[:, 3] - s) / cor[:, 3])[:, None]
    obs[act, es["d_center"]] = (lat / cor[:, 4])[:, None]
    obs[act, es["phase"]] = np.eye(3)[state.phase[act] - 1]
    obs[act, es["corridor_size"]] = cor[:, 3:5] / scale
    obs[act, es["final_leg"]] = state.final_leg[act, None]
    obs[act, es["metering_wait"]] = state.metering_wait[act, None]

    # Entities: the active aircraft, then the goals.
    vel = state.speed[act, None] * np.stack([np.cos(hdg), np.sin(hdg)], axis=-1)
    g = goals.shape[0]
    ent_pos = np.concatenate([pos, goals])
    ent_vel = np.concatenate([vel, np.zeros((g, 2))])
    ent_goal = np.concatenate([state.target[act], goals])
    ent_type = np.concatenate([np.full(act.size, AGENT), np.full(g, GOAL)])
    rel = ent_pos[None, :, :] - pos[:, None, :]                      # (M, E, 2)
    dist = np.hypot(rel[..., 0], rel[..., 1])
    dist[np.arange(act.size), np.arange(act.size)] = np.inf          # not oneself

    # Two nearest aircraft for the ego part.
    m = act.size
    if m > 1:
        d_air = dist[:, :m]
        k2 = min(2, m - 1)
        near = np.argsort(d_air, axis=1, kind="stable")[:, :k2]
        rel_b = to_body_frame(np.take_along_axis(rel[:, :m], near[..., None], axis=1), hdg) / scale
        nb = np.zeros((m, 2, 2))
        nb[:, :k2] = rel_b
        present = np.zeros((m, 2))
        present[:, :k2] = 1.0
        obs[act, es["neighbours"]] = nb.reshape(m, 4)
        obs[act, es["neighbour_present"]] = present

    # Graph: up to K nearest entities within the sensing radius.
    k = layout.max_nodes
    dist_s = np.where(dist <= oc.sensing_radius_m, dist, np.inf)
    order = np.argsort(dist_s, axis=1, kind="stable")[:, :k]           # (M, k')
    kk = order.shape[1]
    valid = np.isfinite(np.take_along_axis(dist_s, order, axis=1))
    ns = layout.node_slices
    nodes = np.zeros((m, k, layout.node_dim))
    sel_rel = np.take_along_axis(rel, order[..., None], axis=1)
    nodes[:, :kk, ns["rel_pos"]] = to_body_frame(sel_rel, hdg) / scale
    nodes[:, :kk, ns["rel_vel"]] = to_body_frame(ent_vel[order] - vel[:, None, :], hdg) / ac.v_max_mps
    nodes[:, :kk, ns["rel_goal"]] = to_body_frame(ent_goal[order] - pos[:, None, :], hdg) / scale
    nodes[:, :kk, ns["entity_type"]] = np.eye(2)[ent_type[order]]
    nodes[:, :kk] *= valid[..., None]
    mask = np.zeros((m, k))
    mask[:, :kk] = valid
    obs[act, layout.nodes] = nodes.reshape(m, -1)
    obs[act, layout.mask] = mask
    np.clip(obs, -oc.clip, oc.clip, out=obs)
    return obs.astype(np.float32)
