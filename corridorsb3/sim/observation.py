"""The observation vector: ego features, then ``K`` graph nodes, then the node mask.

Every position and velocity is relative and in the observing aircraft's body frame (x forward, y left), and the
heading is relative to the current corridor's axis by default, so rotating or translating the whole scene leaves
the observation unchanged. Its size depends on ``K`` only, never on the number of aircraft.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from .aircraft_types import AircraftLimits
from .config import EnvConfig
from .geometry import CHEADING, CLENGTH, CWIDTH, clamp, frame_of_rows
from .neighbours import Nearest, dense_offsets, nearest_entities

#: The newest layout. Bumped whenever the meaning or order of any feature changes; saved models record theirs.
#: 2: the sequencing features of each node (route_ahead .. d_cpa). 3: the route ahead instead of the final goal
#: (every feature local, so a goal may lie at any distance) and the aircraft's own limits (mixed types).
OBS_LAYOUT_VERSION = 3
#: The layout an env builds unless ``observation.layout`` says otherwise (the shipped models read it).
DEFAULT_LAYOUT = 2
#: The layouts an env builds; version 1 is read out of version 2 (:meth:`ObservationLayout.columns_in`).
BUILT_LAYOUTS = (2, 3)

#: Ego features of layouts 1 and 2 in order, with their widths. See docs/reference.md for each one's definition.
EGO_FEATURES: tuple[tuple[str, int], ...] = (
    ("speed", 1),             # (v - v_min) / (v_max - v_min) * 2 - 1
    ("heading", 2),           # cos, sin of heading (corridor-relative, or global with heading_frame="global")
    ("goal", 2),              # goal position, body frame, / position_scale_m
    ("reference", 2),         # entrance in phase 1, exit in phase 2, goal in phase 3; body frame, / scale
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

#: Ego features of layout 3: ``goal`` gives way to the route ahead, and the aircraft's own limits join.
EGO_FEATURES_3: tuple[tuple[str, int], ...] = tuple(
    f for name_width in EGO_FEATURES for f in (
        (("next_gate", 2),      # the gate after the current exit: the next corridor's exit, or on the final leg
                                # the goal (the current exit while the route is still open); body frame, / scale
         ("next_turn", 2),      # cos, sin of (next corridor's axis - current axis); on the final leg of the
                                # bearing from the current exit to the goal; (1, 0) while the route is open
         ("route_left", 1))     # r / (r + position_scale_m), r the route distance still to fly, m
        if name_width[0] == "goal" else
        (("limits", 5), ("done", 1)) if name_width[0] == "done" else (name_width,)))
# limits: own v_min, v_max / the paper's v_max; omega_max / the paper's; a_min, a_max / the paper's a_max.

#: Per-node features of layout 2 in order.
NODE_FEATURES: tuple[tuple[str, int], ...] = (
    ("rel_pos", 2),           # body frame, / position_scale_m
    ("rel_vel", 2),           # body frame, / v_max
    ("rel_goal", 2),          # the entity's goal (a goal's is itself), body frame, / position_scale_m
    # Sequencing features (zero for a goal, and everywhere with ObservationConfig.sequencing false):
    ("route_ahead", 1),       # (its route progress - ego's) / position_scale_m: > 0 ahead of the ego on the route
    ("closing_speed", 1),     # rate at which the distance shrinks, / v_max (< 0: opening)
    ("t_cpa", 1),             # time to closest approach at current velocities, clipped to [0, H], / H
    ("d_cpa", 1),             # distance at that closest approach, / position_scale_m
    ("entity_type", 2),       # one-hot: aircraft, goal
)

#: Per-node features of layout 3: ``rel_goal`` gives way to ``rel_gate``, the entity's reference point (the
#: entrance, exit or goal it now flies to; a goal's is itself), body frame, / position_scale_m.
NODE_FEATURES_3: tuple[tuple[str, int], ...] = tuple(("rel_gate", 2) if f[0] == "rel_goal" else f
                                                     for f in NODE_FEATURES)

AGENT, GOAL = 0, 1


def feature_slices(features: tuple[tuple[str, int], ...], start: int = 0) -> dict[str, slice]:
    """Named slices of consecutive features given as ``(name, width)`` pairs."""
    out = {}
    for name, width in features:
        out[name] = slice(start, start + width)
        start += width
    return out


EGO_SLICES = feature_slices(EGO_FEATURES)
NODE_SLICES = feature_slices(NODE_FEATURES)
# rel_pos, rel_vel and rel_goal (rel_gate in layout 3) are consecutive (x, y) pairs in every layout built.
_PAIRS_X = slice(NODE_SLICES["rel_pos"].start, NODE_SLICES["rel_goal"].stop, 2)
_PAIRS_Y = slice(NODE_SLICES["rel_pos"].start + 1, NODE_SLICES["rel_goal"].stop, 2)
assert NODE_SLICES["rel_vel"].start == _PAIRS_X.start + 2 and NODE_SLICES["rel_goal"].start == _PAIRS_X.start + 4
assert feature_slices(NODE_FEATURES_3)["rel_gate"] == NODE_SLICES["rel_goal"]
EGO_DIM = sum(w for _, w in EGO_FEATURES)
NODE_DIM = sum(w for _, w in NODE_FEATURES)
#: The reference limits of layout 3's ``limits`` feature: the paper's aircraft (Sec. IV.A), m/s, rad/s, m/s^2.
LIMIT_REF_MPS, LIMIT_REF_RADPS, LIMIT_REF_MPS2 = 90.0, 0.075, 2.0

_SEQUENCING = ("route_ahead", "closing_speed", "t_cpa", "d_cpa")
#: The node features of every layout version this package builds, so that a model zip of an older version keeps
#: loading and flying: version 1 is version 2 without the sequencing features (the ego part is the same).
LAYOUT_NODE_FEATURES: dict[int, tuple[tuple[str, int], ...]] = {
    1: tuple(f for f in NODE_FEATURES if f[0] not in _SEQUENCING),
    2: NODE_FEATURES,
    3: NODE_FEATURES_3,
}
#: The ego features of every layout version.
LAYOUT_EGO_FEATURES: dict[int, tuple[tuple[str, int], ...]] = {1: EGO_FEATURES, 2: EGO_FEATURES, 3: EGO_FEATURES_3}


@dataclass(frozen=True)
class ObservationLayout:
    """Where everything lies in the flat observation of length ``size``.

    ``obs[ego]`` is ``(ego_dim,)``; ``obs[nodes].reshape(max_nodes, node_dim)`` are the graph nodes;
    ``obs[mask]`` is ``(max_nodes,)`` with 1 for a real node and 0 for padding.
    """

    max_nodes: int
    version: int = DEFAULT_LAYOUT

    def __post_init__(self) -> None:
        if self.version not in LAYOUT_NODE_FEATURES:
            raise ValueError(f"observation layout version {self.version!r} is not one this corridorsb3 builds "
                             f"({', '.join(map(str, LAYOUT_NODE_FEATURES))})")

    @classmethod
    def of(cls, config: EnvConfig) -> "ObservationLayout":
        """The layout an env of ``config`` builds (``observation.max_nodes`` and ``observation.layout``)."""
        return cls(max_nodes=config.observation.max_nodes, version=config.observation.layout)

    @property
    def built(self) -> "ObservationLayout":
        """The layout an env builds for a policy of this one: itself, or for version 1 version 2 (whose
        columns it reads, :meth:`columns_in`)."""
        return self if self.version in BUILT_LAYOUTS else ObservationLayout(self.max_nodes, 2)

    @functools.cached_property
    def ego_dim(self) -> int:
        return sum(w for _, w in LAYOUT_EGO_FEATURES[self.version])

    @functools.cached_property
    def node_dim(self) -> int:
        return sum(w for _, w in LAYOUT_NODE_FEATURES[self.version])

    @functools.cached_property
    def ego(self) -> slice:
        return slice(0, self.ego_dim)

    @functools.cached_property
    def nodes(self) -> slice:
        return slice(self.ego_dim, self.ego_dim + self.max_nodes * self.node_dim)

    @functools.cached_property
    def mask(self) -> slice:
        return slice(self.nodes.stop, self.nodes.stop + self.max_nodes)

    @functools.cached_property
    def size(self) -> int:
        return self.mask.stop

    @functools.cached_property
    def ego_slices(self) -> dict[str, slice]:
        """Named slices into the ego part (and so into the whole vector, which starts with it)."""
        return feature_slices(LAYOUT_EGO_FEATURES[self.version])

    @functools.cached_property
    def node_slices(self) -> dict[str, slice]:
        """Named slices into one node's ``node_dim`` features."""
        return feature_slices(LAYOUT_NODE_FEATURES[self.version])

    def columns_in(self, built: "ObservationLayout") -> np.ndarray:
        """Indices, into an observation of layout ``built`` (what the env builds), of this layout's columns in
        order: how the package builds an older layout for a model trained on it. Both need the same
        ``max_nodes``, and ``built`` every feature of this one.

        :raises ValueError: naming what does not match.
        """
        if built.max_nodes != self.max_nodes:
            raise ValueError(f"a layout of max_nodes {self.max_nodes} cannot be built from one of {built.max_nodes}")
        have, have_ego = built.node_slices, built.ego_slices
        missing = [name for name, _ in LAYOUT_NODE_FEATURES[self.version] if name not in have]
        missing += [name for name, _ in LAYOUT_EGO_FEATURES[self.version] if name not in have_ego]
        if missing:
            raise ValueError(f"observation layout {built.version} lacks {', '.join(missing)} of layout {self.version}")
        node = np.concatenate([np.arange(have[name].start, have[name].stop)
                               for name, _ in LAYOUT_NODE_FEATURES[self.version]])
        ego = np.concatenate([np.arange(have_ego[name].start, have_ego[name].stop)
                              for name, _ in LAYOUT_EGO_FEATURES[self.version]])
        nodes = built.nodes.start + (np.arange(self.max_nodes)[:, None] * built.node_dim + node).reshape(-1)
        return np.concatenate([ego, nodes, np.arange(built.mask.start, built.mask.stop)])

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
    corridor: np.ndarray       # (N,) int, current corridor's row of the corridor table
    phase: np.ndarray          # (N,) int in {1, 2, 3}
    final_leg: np.ndarray      # (N,) bool
    target: np.ndarray         # (N, 2) m, the goal, or the current corridor's exit while the goal is unassigned
    reference: np.ndarray      # (N, 2) m, the point the phase reward is measured to
    metering_wait: np.ndarray  # (N,) in [0, 1]
    progress: np.ndarray | None = None  # (N,) m along the route (engine.Fleet.route_progress); None: zeros
    episodes: int = 1          # rows are this many equal, contiguous episodes; aircraft see only their own
    geometry: "EntityGeometry | None" = None  # these rows' sense_entities(...), when the caller has it already
    s: np.ndarray | None = None    # (N,) m along the current corridor (corridor_frame), likewise
    lat: np.ndarray | None = None  # (N,) m across it
    # Layout 3's route ahead (Fleet.route_ahead) and every layout's own limits (None: config.aircraft's):
    next_gate: np.ndarray | None = None     # (N, 2) m
    next_turn_rad: np.ndarray | None = None  # (N,)
    route_left_m: np.ndarray | None = None  # (N,)
    limits: "AircraftLimits | None" = None


@dataclass(frozen=True)
class EntityGeometry(Nearest):
    """What each of ``M`` aircraft senses, over the ``E = N + G`` entities of its episode (its ``N`` aircraft,
    then the ``G`` goals): the one definition of the sensed set, read by the observation and by the tactical
    deconfliction layers alike. Sparse: per row only its ``kk = min(K, E)`` node slots and its two nearest
    aircraft (the :class:`~corridorsb3.sim.neighbours.Nearest` fields, :func:`nearest_entities` finds them), never
    ``(M, E)`` arrays.

    :param pos: ``(M, 2)`` m, ``active`` ``(M,)`` and ``goals`` ``(B, G, 2)`` m: what it was computed from (copies),
        for the dense views :attr:`live` and :meth:`sensed_aircraft`.
    """

    pos: np.ndarray
    active: np.ndarray
    goals: np.ndarray

    #: The fields indexed by row (goals are per episode).
    _ROWS = tuple(f.name for f in dataclasses.fields(Nearest)) + ("pos", "active")

    def rows(self, index: np.ndarray | slice) -> "EntityGeometry":
        """The geometry of a subset of the rows (whole episodes, in any order: entity indices stay per episode)."""
        m, b = self.pos.shape[0], self.goals.shape[0]
        n = m // b
        episodes = np.arange(m)[index].reshape(-1, n)[:, 0] // n
        return EntityGeometry(**{f: getattr(self, f)[index] for f in self._ROWS}, goals=self.goals[episodes])

    @property
    def live(self) -> np.ndarray:
        """``(M, E)`` the distance of every entity of the row's episode, ``inf`` for an inactive aircraft and for
        oneself. Dense, built on demand (tests, small episodes): nothing on the engine's path reads it."""
        return dense_offsets(self.pos, self.active, self.goals)[3]

    def sensed_aircraft(self, n_agents: int) -> np.ndarray:
        """``(M, N)`` bool: which aircraft of its episode each aircraft senses (a node of its graph). Dense: for
        tests and small episodes."""
        m = self.order.shape[0]
        out = np.zeros((m, n_agents + 1), dtype=bool)
        np.put_along_axis(out, np.minimum(self.order, n_agents), self.valid & (self.order < n_agents), axis=1)
        return out[:, :n_agents]


def sense_entities(config: EnvConfig, goals: np.ndarray, pos: np.ndarray, active: np.ndarray,
                   episodes: int) -> EntityGeometry:
    """:class:`EntityGeometry` of ``B = episodes`` equal, contiguous episodes: ``pos`` ``(M, 2)`` m, ``active``
    ``(M,)``, ``goals`` ``(G, 2)`` m, or ``(B, G, 2)``: each episode's own. The search is
    ``config.observation.neighbour_search``'s (:func:`corridorsb3.sim.neighbours.resolve`); every one gives the
    same geometry, bit for bit."""
    oc = config.observation
    goals = np.broadcast_to(goals, (episodes, *goals.shape[-2:]))
    pos, active = np.array(pos, dtype=float), np.array(active, dtype=bool)
    near = nearest_entities(pos, active, goals, oc.max_nodes, oc.sensing_radius_m, oc.neighbour_search)
    return EntityGeometry(**vars(near), pos=pos, active=active, goals=goals)


def _body(x: np.ndarray, y: np.ndarray, cos_h: np.ndarray, sin_h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-frame components -> body frame (x forward, y left); ``cos_h``/``sin_h`` broadcast."""
    return cos_h * x + sin_h * y, cos_h * y - sin_h * x


def build_observations(config: EnvConfig, layout: ObservationLayout, corridors: np.ndarray, goals: np.ndarray,
                       state: FleetState) -> np.ndarray:
    """Observations ``(N, layout.size)`` float32 of every aircraft; an inactive one is zeros but its done flag.

    :param corridors: ``(C, 5)`` corridor array, indexed by ``state.corridor``.
    :param goals: ``(G, 2)`` goal positions in m, or ``(B, G, 2)``: each episode's own.
    """
    oc = config.observation
    n = state.pos.shape[0]
    inv_scale = 1.0 / oc.position_scale_m
    es = layout.ego_slices
    obs = np.zeros((n, layout.size), dtype=np.float32)
    obs[~state.active, es["done"]] = 1.0
    act = np.flatnonzero(state.active)
    m = act.size
    if m == 0:
        return obs
    every = m == n
    if every:
        # Every aircraft flies (the common case): views instead of gathered copies, and the rows are assembled
        # in place, ego, nodes and mask being views of ``full``.
        act = slice(None)
    full = np.zeros((m, layout.size)) if every else None
    ego = full[:, layout.ego] if every else np.zeros((m, layout.ego_dim))
    pos, hdg = state.pos[act], state.heading[act]
    cos_h, sin_h = np.cos(hdg), np.sin(hdg)
    cor = corridors[state.corridor[act]]
    lim = (AircraftLimits.uniform(config.aircraft, n) if state.limits is None else state.limits).rows(act)

    ego[:, es["speed"].start] = 2.0 * (state.speed[act] - lim.v_min_mps) / (lim.v_max_mps - lim.v_min_mps) - 1.0
    rel_hdg = hdg - cor[:, CHEADING]
    cos_e, sin_e = np.cos(rel_hdg), np.sin(rel_hdg)
    h0, e0 = es["heading"].start, es["heading_error"].start
    ego[:, h0], ego[:, h0 + 1] = (cos_e, sin_e) if oc.heading_frame == "corridor" else (cos_h, sin_h)
    ego[:, e0], ego[:, e0 + 1] = cos_e, sin_e
    if "goal" in es:
        tgt = state.target[act] - pos
        g0 = es["goal"].start
        ego[:, g0], ego[:, g0 + 1] = _body(tgt[:, 0] * inv_scale, tgt[:, 1] * inv_scale, cos_h, sin_h)
    else:
        if state.next_gate is None or state.next_turn_rad is None or state.route_left_m is None:
            raise ValueError("observation layout 3 needs the route ahead: FleetState.next_gate, next_turn_rad and "
                             "route_left_m (Fleet.route_ahead)")
        gate = state.next_gate[act] - pos
        g0 = es["next_gate"].start
        ego[:, g0], ego[:, g0 + 1] = _body(gate[:, 0] * inv_scale, gate[:, 1] * inv_scale, cos_h, sin_h)
        turn = state.next_turn_rad[act]
        ego[:, es["next_turn"].start], ego[:, es["next_turn"].start + 1] = np.cos(turn), np.sin(turn)
        left = np.maximum(state.route_left_m[act], 0.0)
        ego[:, es["route_left"].start] = left / (left + oc.position_scale_m)
        l0 = es["limits"].start
        ego[:, l0] = lim.v_min_mps / LIMIT_REF_MPS
        ego[:, l0 + 1] = lim.v_max_mps / LIMIT_REF_MPS
        ego[:, l0 + 2] = lim.omega_max_radps / LIMIT_REF_RADPS
        ego[:, l0 + 3] = lim.a_min_mps2 / LIMIT_REF_MPS2
        ego[:, l0 + 4] = lim.a_max_mps2 / LIMIT_REF_MPS2
    ref = state.reference[act] - pos
    f0 = es["reference"].start
    ego[:, f0], ego[:, f0 + 1] = _body(ref[:, 0] * inv_scale, ref[:, 1] * inv_scale, cos_h, sin_h)

    s_ax, lat = frame_of_rows(cor, pos) if state.s is None else (state.s[act], state.lat[act])
    ego[:, es["d_entrance"].start] = s_ax / cor[:, CLENGTH]
    ego[:, es["d_exit"].start] = (cor[:, CLENGTH] - s_ax) / cor[:, CLENGTH]
    ego[:, es["d_center"].start] = lat / cor[:, CWIDTH]
    ego[np.arange(m), es["phase"].start + state.phase[act] - 1] = 1.0
    ego[:, es["corridor_size"]] = cor[:, CLENGTH:CWIDTH + 1] * inv_scale
    ego[:, es["final_leg"].start] = state.final_leg[act]
    ego[:, es["metering_wait"].start] = state.metering_wait[act]

    nodes, mask, nb, present = _entities(config, layout, goals, state, out=full)
    ego[:, es["neighbours"]] = nb[act]
    ego[:, es["neighbour_present"]] = present[act]
    if not every:
        full = np.concatenate([ego, nodes[act].reshape(m, -1), mask[act]], axis=1)
    clamp(full, -oc.clip, oc.clip, out=full)
    obs[act] = full
    return obs


def _entities(config: EnvConfig, layout: ObservationLayout, goals: np.ndarray, state: FleetState,
              out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Graph nodes ``(M, K, F)``, mask ``(M, K)``, the two nearest aircraft ``(M, 4)`` and their presence
    ``(M, 2)`` for every row, computed episode by episode: entities are the episode's active aircraft, then the
    goals; inactive aircraft and oneself are at infinite distance.

    :param out: ``(M, layout.size)`` zeros: the nodes and the mask are written into its columns (and returned
        as views of it) instead of new arrays.
    """
    oc, ac = config.observation, config.aircraft
    b = state.episodes
    n = state.pos.shape[0] // b
    g = goals.shape[-2]
    m, e = b * n, n + g
    inv_scale = 1.0 / oc.position_scale_m
    hdg = state.heading
    ch, sh = np.cos(hdg)[:, None], np.sin(hdg)[:, None]                # (M, 1)
    # Per-episode entity table (B, E, 7): x, y, vx, vy of the aircraft then the goals, each one's target, and
    # its route progress (0 for a goal).
    ent = np.empty((b, e, 7))
    ent[:, :n, 0:2] = state.pos.reshape(b, n, 2)
    ent[:, n:, 0:2] = goals
    ent[:, :n, 2] = (state.speed * ch[:, 0]).reshape(b, n)
    ent[:, :n, 3] = (state.speed * sh[:, 0]).reshape(b, n)
    ent[:, n:, 2:4] = 0.0
    # Each aircraft's goal (layouts 1-2) or the gate it now flies to (layout 3).
    ent[:, :n, 4:6] = (state.target if "rel_goal" in layout.node_slices else state.reference).reshape(b, n, 2)
    ent[:, n:, 4:6] = goals
    progress = np.zeros(m) if state.progress is None else state.progress
    ent[:, :n, 6] = progress.reshape(b, n)
    ent[:, n:, 6] = 0.0
    geo = state.geometry or sense_entities(config, goals, state.pos, state.active, b)
    order, valid = geo.order, geo.valid
    base = (np.arange(m) // n * e)[:, None]                            # first entity of each row's episode

    nb = np.zeros((m, 2, 2))
    present = np.zeros((m, 2))
    if n > 1:
        k2 = min(2, n - 1)
        ok = geo.near_ok
        bx, by = _body(geo.near_dx, geo.near_dy, ch, sh)
        nb[:, :k2, 0], nb[:, :k2, 1] = bx * inv_scale * ok, by * inv_scale * ok
        present[:, :k2] = ok

    k = layout.max_nodes
    kk = order.shape[1]
    # Relative position, velocity and goal of each node, rotated into the body frame in one pass.
    sel = ent.reshape(b * e, 7)[base + order]                          # (M, kk, 7)
    wx = np.stack([geo.dx, sel[..., 2] - state.speed[:, None] * ch, sel[..., 4] - state.pos[:, 0:1]],
                  axis=-1)                                             # (M, kk, 3)
    wy = np.stack([geo.dy, sel[..., 3] - state.speed[:, None] * sh, sel[..., 5] - state.pos[:, 1:2]],
                  axis=-1)
    c3, s3 = ch[:, :, None], sh[:, :, None]
    scale = np.array([inv_scale, 1.0 / ac.v_max_mps, inv_scale]) * valid[..., None]
    ns = layout.node_slices
    is_goal = order >= n
    if out is None:
        nodes, mask = np.zeros((m, k, layout.node_dim)), np.zeros((m, k))
    else:
        nodes, mask = out[:, layout.nodes].reshape(m, k, layout.node_dim), out[:, layout.mask]
    # rel_pos, rel_vel and rel_goal (rel_gate) are consecutive (x, y) pairs: x at even columns 0, 2, 4, y at odd.
    nodes[:, :kk, _PAIRS_X] = (c3 * wx + s3 * wy) * scale
    nodes[:, :kk, _PAIRS_Y] = (c3 * wy - s3 * wx) * scale
    if oc.sequencing:
        _sequencing(nodes[:, :kk], wx[..., :2], wy[..., :2], sel[..., 6] - progress[:, None], ~is_goal & valid,
                    oc, ac.v_max_mps)
    nodes[:, :kk, ns["entity_type"].start + AGENT] = ~is_goal & valid
    nodes[:, :kk, ns["entity_type"].start + GOAL] = is_goal & valid
    mask[:, :kk] = valid
    return nodes, mask, nb.reshape(m, 4), present


def _sequencing(nodes: np.ndarray, wx: np.ndarray, wy: np.ndarray, ahead_m: np.ndarray, aircraft: np.ndarray,
                oc, v_max_mps: float) -> None:
    """Fill the sequencing features of aircraft nodes in place (frame-free, so no rotation is needed).

    :param nodes: ``(M, k, F)`` node features, written in the sequencing columns.
    :param wx: ``(M, k, 2)`` world-frame x of the relative position (m) and relative velocity (m/s).
    :param wy: the same for y.
    :param ahead_m: ``(M, k)`` route progress of the node minus the ego's, m.
    :param aircraft: ``(M, k)`` True for a real aircraft node.
    """
    ns = NODE_SLICES   # the sequencing columns lie alike in layouts 2 and 3
    px, py, vx, vy = wx[..., 0], wy[..., 0], wx[..., 1], wy[..., 1]
    dist = np.maximum(np.hypot(px, py), 1e-6)
    pv = px * vx + py * vy
    vv = vx * vx + vy * vy
    horizon = oc.cpa_horizon_s
    t = clamp(np.divide(-pv, vv, out=np.zeros_like(pv), where=vv > 1e-9), 0.0, horizon)
    d = np.hypot(px + vx * t, py + vy * t)
    inv_scale = 1.0 / oc.position_scale_m
    nodes[..., ns["route_ahead"].start] = ahead_m * inv_scale * aircraft
    nodes[..., ns["closing_speed"].start] = -pv / dist / v_max_mps * aircraft
    nodes[..., ns["t_cpa"].start] = t / horizon * aircraft
    nodes[..., ns["d_cpa"].start] = d * inv_scale * aircraft
