"""Corridor networks written in a YAML file: corridors, the route graph (merges and splits), metered goals and
several inflows, flown by the same engine, env and metrics as the plugin scenarios.

The format is documented in ``docs/networks.md``. :func:`load_network` reads and validates a file: every
problem is one :class:`NetworkError` line naming the key path. :func:`network_scenario_class` makes the
:class:`~corridorsb3.sim.scenario.Scenario` subclass that flies it, which is what a scenario name that is a file
path resolves to (:mod:`corridorsb3.sim.registry`).
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .config import EnvConfig
from .geometry import Corridor, rotate, wrap_angle
from .scenario import (Goal, Layout, Route, Scenario, Spawn, authors_spawn, authors_spawn_box, check_authors_spawn,
                       draw_separated, lattice_points)

NETWORK_FORMAT = 1
MAX_FILE_BYTES = 256 * 1024
MAX_CORRIDORS = 64
MAX_GOALS = 16
MAX_INFLOWS = 16
MAX_COORDINATE_M = 1.0e6
_PROBABILITY_TOLERANCE = 1e-6
NETWORK_SUFFIXES = (".yaml", ".yml")


class NetworkError(ValueError):
    """A network file that cannot be flown; the message is one line that names the file and the key path."""


@dataclass(frozen=True)
class SpawnArea:
    """Where an inflow's aircraft appear: a rectangle upstream of its first corridor's entrance, along the axis.

    :param gap_m: from the entrance to the near edge.
    :param depth_m: along the axis.
    :param width_m: across the axis, centred on it.
    :param heading_noise_rad: headings point at the entrance, plus uniform noise of this half-width.
    """

    gap_m: float = 400.0
    depth_m: float = 1800.0
    width_m: float = 3000.0
    heading_noise_rad: float = 0.35

    @property
    def s_range(self) -> tuple[float, float]:
        """Along the axis from the entrance, m: ``(far edge, near edge)``, both negative (upstream)."""
        return (-self.gap_m - self.depth_m, -self.gap_m)

    @property
    def lat_range(self) -> tuple[float, float]:
        """Across the axis, m."""
        return (-0.5 * self.width_m, 0.5 * self.width_m)


@dataclass(frozen=True)
class Inflow:
    """A traffic source: ``share`` of the episode's aircraft spawn in ``spawn`` and start at ``corridor``."""

    id: str
    corridor: int
    share: float
    spawn: SpawnArea


@dataclass(frozen=True)
class Successor:
    """What follows a corridor's exit: corridors with probabilities (one of them, probability 1: a plain next
    corridor; several: a split), or a goal."""

    corridors: tuple[int, ...] = ()
    probabilities: tuple[float, ...] = ()
    goal: int | None = None


@dataclass(frozen=True)
class Network:
    """A parsed, validated network file. ``text`` and ``sha256`` are the file's content, as a model records it."""

    name: str
    corridor_ids: tuple[str, ...]
    corridors: tuple[Corridor, ...]
    successors: tuple[Successor, ...]
    goal_ids: tuple[str, ...]
    goals: tuple[Goal, ...]
    inflows: tuple[Inflow, ...]
    aircraft: int | None
    episode_s: float | None
    text: str
    sha256: str

    def counts(self) -> str:
        """``"7 corridors, 2 goals, 2 inflows"`` (``"1 corridor"``, not ``"1 corridors"``)."""
        return ", ".join(f"{n} {noun}{'' if n == 1 else 's'}" for n, noun in (
            (len(self.corridors), "corridor"), (len(self.goals), "goal"), (len(self.inflows), "inflow")))

    def merges(self) -> list[str]:
        """Ids of corridors that more than one corridor leads into (inflows are not corridors: two inflows into
        one corridor share its spawn side, they do not merge two routes)."""
        count = np.zeros(len(self.corridors), dtype=int)
        for s in self.successors:
            for c in set(s.corridors):
                count[c] += 1
        return [self.corridor_ids[c] for c in np.flatnonzero(count > 1)]

    def splits(self) -> list[str]:
        return [self.corridor_ids[i] for i, s in enumerate(self.successors) if len(s.corridors) > 1]

    def route_edges(self) -> list[tuple[int, int | None, int | None]]:
        """``(from corridor, to corridor or None, to goal or None)`` for every arrow of the route graph."""
        out = []
        for i, s in enumerate(self.successors):
            out += [(i, c, None) for c in s.corridors]
            if s.goal is not None:
                out.append((i, None, s.goal))
        return out


# --- parsing --------------------------------------------------------------------------------------------------
_TOP_KEYS = {"format", "name", "corridors", "goals", "inflows", "episode"}
_CORRIDOR_KEYS = {"id", "entrance_m", "heading_deg", "heading_rad", "length_m", "width_m", "next", "goal"}
_GOAL_KEYS = {"id", "position_m", "metering_interval_s"}
_INFLOW_KEYS = {"id", "corridor", "share", "spawn"}
_SPAWN_KEYS = {"gap_m", "depth_m", "width_m", "heading_noise_rad"}
_EPISODE_KEYS = {"aircraft", "episode_s"}


class _Reader:
    """Typed access to the parsed YAML with key paths in every error."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, path: str, message: str) -> NetworkError:
        return NetworkError(f"network {self.source}: {path}: {message}" if path else f"network {self.source}: {message}")

    def mapping(self, value: Any, path: str, keys: set[str], required: tuple[str, ...] = ()) -> dict:
        if value is None and not path:
            raise self.fail(path, "the file is empty; a network file has corridors, goals and inflows "
                                  "(docs/networks.md)")
        if not isinstance(value, dict):
            kind = {list: "a list", str: "a text", type(None): "nothing"}.get(type(value), type(value).__name__)
            raise self.fail(path, f"must be a mapping of key: value entries, got {kind}")
        unknown = sorted(str(k) for k in value if k not in keys)
        if unknown:
            raise self.fail(path, f"unknown key {unknown[0]!r}; known: {', '.join(sorted(keys))}")
        for k in required:
            if k not in value:
                raise self.fail(path, f"missing key {k!r}")
        return value

    def items(self, value: Any, path: str, limit: int) -> list:
        if not isinstance(value, list) or not value:
            raise self.fail(path, "must be a non-empty list")
        if len(value) > limit:
            raise self.fail(path, f"{len(value)} entries; at most {limit}")
        return value

    def number(self, value: Any, path: str, low: float | None = None, positive: bool = False,
               bound: float = MAX_COORDINATE_M) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(path, f"must be a number, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise self.fail(path, f"must be finite, got {value!r}")
        if positive and v <= 0:
            raise self.fail(path, f"must be positive, got {value!r}")
        if low is not None and v < low:
            raise self.fail(path, f"must be >= {low:g}, got {value!r}")
        if abs(v) > bound:
            raise self.fail(path, f"must be in [{low:g}, {bound:g}], got {value!r}" if low is not None
                            else f"must be within +-{bound:g}, got {value!r}")
        return v

    def point(self, value: Any, path: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(path, f"must be [x, y] in m, got {value!r}")
        return self.number(value[0], f"{path}[0]"), self.number(value[1], f"{path}[1]")

    def ident(self, value: Any, path: str) -> str:
        if not isinstance(value, (str, int)) or isinstance(value, bool) or not str(value).strip():
            raise self.fail(path, f"must be a name, got {value!r}")
        return str(value)


def parse_network(text: str, source: str = "<string>") -> Network:
    """Parse and validate a network file's ``text``.

    :raises NetworkError: one line naming ``source`` and the key path.
    """
    import yaml

    r = _Reader(source)
    if len(text.encode()) > MAX_FILE_BYTES:
        raise r.fail("", f"larger than {MAX_FILE_BYTES // 1024} KiB")
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise r.fail("", f"not valid YAML{where}: {getattr(exc, 'problem', None) or exc}") from None
    return network_from_mapping(doc, source, text)


def network_from_mapping(doc: Any, source: str = "<mapping>", text: str = "") -> Network:
    """:func:`parse_network` of a file's parsed content ``doc`` (what ``yaml.safe_load`` gives): the same checks,
    without the text (the generator's draws: ``text`` is the file they would be written as, or empty).

    :raises NetworkError: one line naming ``source`` and the key path.
    """
    r = _Reader(source)
    doc = r.mapping(doc, "", _TOP_KEYS, required=("corridors", "goals", "inflows"))
    if doc.get("format", NETWORK_FORMAT) != NETWORK_FORMAT:
        raise r.fail("format", f"this corridorsb3 reads format {NETWORK_FORMAT}, got {doc['format']!r}")
    name = r.ident(doc.get("name", Path(source).stem), "name")

    raw_c = r.items(doc["corridors"], "corridors", MAX_CORRIDORS)
    raw_g = r.items(doc["goals"], "goals", MAX_GOALS)
    raw_f = r.items(doc["inflows"], "inflows", MAX_INFLOWS)
    c_ids = _ids(r, raw_c, "corridors", _CORRIDOR_KEYS, ("id", "entrance_m", "length_m", "width_m"))
    g_ids = _ids(r, raw_g, "goals", _GOAL_KEYS, ("id", "position_m"))

    corridors, successors = [], []
    for k, c in enumerate(raw_c):
        path = f"corridors[{k}]"
        x, y = r.point(c["entrance_m"], f"{path}.entrance_m")
        if ("heading_deg" in c) == ("heading_rad" in c):
            raise r.fail(path, "give exactly one of heading_deg and heading_rad")
        heading = (math.radians(r.number(c["heading_deg"], f"{path}.heading_deg")) if "heading_deg" in c
                   else r.number(c["heading_rad"], f"{path}.heading_rad"))
        corridors.append(Corridor(x, y, heading, r.number(c["length_m"], f"{path}.length_m", positive=True),
                                  r.number(c["width_m"], f"{path}.width_m", positive=True)))
        if ("next" in c) == ("goal" in c):
            raise r.fail(path, "give exactly one of next (corridors) and goal")
        if "goal" in c:
            successors.append(Successor(goal=_lookup(r, g_ids, c["goal"], f"{path}.goal", "goal")))
            continue
        nxt = c["next"]
        if isinstance(nxt, dict):
            if not nxt:
                raise r.fail(f"{path}.next", "an empty split")
            ids = [_lookup(r, c_ids, key, f"{path}.next.{key}", "corridor") for key in nxt]
            probs = [r.number(p, f"{path}.next.{key}", low=0.0, bound=1.0) for key, p in nxt.items()]
            for key, p in zip(nxt, probs):
                if p == 0:
                    raise r.fail(f"{path}.next.{key}", "a branch of probability 0 is never flown; remove it")
            if abs(sum(probs) - 1.0) > _PROBABILITY_TOLERANCE:
                raise r.fail(f"{path}.next", f"probabilities sum to {sum(probs):g}, not 1")
            successors.append(Successor(tuple(ids), tuple(probs)))
        else:
            successors.append(Successor((_lookup(r, c_ids, nxt, f"{path}.next", "corridor"),), (1.0,)))
        if k in successors[-1].corridors:
            raise r.fail(f"{path}.next", f"corridor {c_ids[k]!r} leads into itself")

    goals = []
    for k, g in enumerate(raw_g):
        path = f"goals[{k}]"
        x, y = r.point(g["position_m"], f"{path}.position_m")
        interval = g.get("metering_interval_s")
        goals.append(Goal(x, y, None if interval is None else
                          r.number(interval, f"{path}.metering_interval_s", low=0.0, bound=3600.0)))

    inflows = []
    for k, f in enumerate(raw_f):
        path = f"inflows[{k}]"
        r.mapping(f, path, _INFLOW_KEYS, required=("corridor", "share"))
        fid = r.ident(f.get("id", str(k)), f"{path}.id")
        corridor = _lookup(r, c_ids, f["corridor"], f"{path}.corridor", "corridor")
        share = r.number(f["share"], f"{path}.share", low=0.0, bound=1.0)
        sp = r.mapping(f.get("spawn", {}), f"{path}.spawn", _SPAWN_KEYS)
        spawn = SpawnArea(**{key: r.number(v, f"{path}.spawn.{key}", low=0.0) for key, v in sp.items()})
        inflows.append(Inflow(fid, corridor, share, spawn))
    if len({f.id for f in inflows}) < len(inflows):
        raise r.fail("inflows", "inflow ids must be unique")
    total = sum(f.share for f in inflows)
    if abs(total - 1.0) > _PROBABILITY_TOLERANCE:
        raise r.fail("inflows", f"shares sum to {total:g}, not 1")

    ep = r.mapping(doc.get("episode", {}), "episode", _EPISODE_KEYS)
    aircraft = None
    if "aircraft" in ep:
        a = ep["aircraft"]
        if isinstance(a, bool) or not isinstance(a, int) or not 1 <= a <= 1000:
            raise r.fail("episode.aircraft", f"must be an integer in 1..1000, got {a!r}")
        aircraft = a
    episode_s = (r.number(ep["episode_s"], "episode.episode_s", positive=True, bound=86400.0)
                 if "episode_s" in ep else None)

    net = Network(name, tuple(c_ids), tuple(corridors), tuple(successors), tuple(g_ids), tuple(goals),
                  tuple(inflows), aircraft, episode_s, text, hashlib.sha256(text.encode()).hexdigest() if text else "")
    _check_graph(r, net)
    return net


def _ids(r: _Reader, raw: list, path: str, keys: set[str], required: tuple[str, ...]) -> list[str]:
    ids = []
    for k, item in enumerate(raw):
        r.mapping(item, f"{path}[{k}]", keys, required)
        ids.append(r.ident(item["id"], f"{path}[{k}].id"))
        if ids[-1] in ids[:-1]:
            raise r.fail(f"{path}[{k}].id", f"duplicate id {ids[-1]!r}")
    return ids


def _lookup(r: _Reader, ids: list[str], value: Any, path: str, kind: str) -> int:
    key = str(value) if isinstance(value, (str, int)) and not isinstance(value, bool) else None
    if key is None or key not in ids:
        raise r.fail(path, f"unknown {kind} id {value!r}; known: {', '.join(ids)}")
    return ids.index(key)


def _check_graph(r: _Reader, net: Network) -> None:
    """Every corridor is reached from an inflow, every goal is reached, and every reached corridor has a way out
    to a goal (no route cycle without an exit)."""
    n = len(net.corridors)
    reached = np.zeros(n, dtype=bool)
    stack = [f.corridor for f in net.inflows]
    while stack:
        c = stack.pop()
        if not reached[c]:
            reached[c] = True
            stack += list(net.successors[c].corridors)
    for c in np.flatnonzero(~reached):
        raise r.fail(f"corridors[{c}]", f"corridor {net.corridor_ids[c]!r} is not reached from any inflow")
    out = np.array([s.goal is not None for s in net.successors])
    changed = True
    while changed:
        new = out | np.array([any(out[c] for c in s.corridors) for s in net.successors])
        changed = bool((new != out).any())
        out = new
    for c in np.flatnonzero(~out):
        # Every successor of a corridor without a way out has none either: walk until the walk repeats.
        path = [int(c)]
        while (nxt := net.successors[path[-1]].corridors[0]) not in path:
            path.append(nxt)
        cycle = path[path.index(nxt):] + [nxt]
        raise r.fail(f"corridors[{nxt}].next", "a route cycle with no way out: "
                     + " -> ".join(net.corridor_ids[k] for k in cycle))
    goals_reached = {s.goal for s in net.successors if s.goal is not None}
    for g, gid in enumerate(net.goal_ids):
        if g not in goals_reached:
            raise r.fail(f"goals[{g}]", f"goal {gid!r} is unreachable: no corridor leads to it")


def load_network(path: str | os.PathLike) -> Network:
    """Read and validate a network file (at most :data:`MAX_FILE_BYTES`).

    :raises NetworkError: one line (also for a file that cannot be read).
    """
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise NetworkError(f"network {path}: larger than {MAX_FILE_BYTES // 1024} KiB")
        with open(p, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise NetworkError(f"network {path}: cannot read it: {exc.strerror or exc}") from None
    try:
        text = data.decode()
    except UnicodeDecodeError:
        raise NetworkError(f"network {path}: not UTF-8 text") from None
    return parse_network(text, str(path))


def is_network_path(name: str) -> bool:
    """Whether a scenario name is a network file's path (by its suffix)."""
    return isinstance(name, str) and name.lower().endswith(NETWORK_SUFFIXES)


# --- the scenario ---------------------------------------------------------------------------------------------
@dataclass
class NetworkScenario(Scenario):
    """Flies a :class:`Network`. Use :func:`network_scenario_class`, which binds one; it takes no parameters (edit
    the file instead)."""

    network: ClassVar[Network]

    @classmethod
    def default_hyperparams(cls) -> dict:
        return {} if cls.network.aircraft is None else {"n_agents": cls.network.aircraft}

    def env_defaults(self) -> dict:
        return {} if self.network.episode_s is None else {"episode_s": self.network.episode_s}

    def make_layout(self) -> Layout:
        return Layout(self.network.corridors, self.network.goals)

    def corridor_labels(self) -> tuple[str, ...]:
        return self.network.corridor_ids

    def route_arrows(self) -> np.ndarray:
        net = self.network
        out = [np.concatenate([net.corridors[a].exit,
                               net.corridors[c].entrance if c is not None else net.goals[g].position])
               for a, c, g in net.route_edges()]
        return np.array(out).reshape(-1, 4)

    def inflow_of(self, n_agents: int) -> np.ndarray:
        """``(N,)`` the inflow of each aircraft: shares by largest remainder, in contiguous blocks."""
        shares = np.array([f.share for f in self.network.inflows])
        exact = shares * n_agents
        counts = np.floor(exact).astype(int)
        left = n_agents - counts.sum()
        counts[np.argsort(-(exact - counts), kind="stable")[:left]] += 1
        return np.repeat(np.arange(len(shares)), counts)

    def _extend(self, corridors: tuple[int, ...]) -> Route:
        """Follow single successors from the route's last corridor to a goal or a split."""
        out = list(corridors)
        while True:
            succ = self.network.successors[out[-1]]
            if succ.goal is not None:
                return Route(tuple(out), succ.goal)
            if len(succ.corridors) > 1:
                return Route(tuple(out), None)
            out.append(succ.corridors[0])

    def routes(self, rng: np.random.Generator, n_agents: int) -> list[Route]:
        starts = [self._extend((f.corridor,)) for f in self.network.inflows]
        return [starts[k] for k in self.inflow_of(n_agents)]

    def on_exit(self, rng: np.random.Generator, agent: int, route: Route, corridor: int) -> Route:
        # An open route ends at a split (see _extend), so this is its exit.
        if route.goal is not None or corridor != route.corridors[-1]:
            return route
        succ = self.network.successors[corridor]
        u = rng.random()
        pick = int(np.searchsorted(np.cumsum(succ.probabilities), u, side="right"))
        return self._extend(route.corridors + (succ.corridors[min(pick, len(succ.corridors) - 1)],))

    def lattice_placement(self, n_agents: int, config: EnvConfig) -> list[np.ndarray]:
        """Per inflow, the ``(count, 2)`` world positions (m) of its aircraft in a deterministic placement at
        separation: the inflows take turns, each the next point of its spawn area's hexagonal lattice that is
        clear of every point taken so far. It is what the spawn falls back on, and the test of whether a size fits.

        :raises NetworkError: when an inflow's lattice runs out (too small, or overlapped by another's).
        """
        counts = np.bincount(self.inflow_of(n_agents), minlength=len(self.network.inflows))
        lattices = []
        for f in self.network.inflows:
            c, a = self.network.corridors[f.corridor], f.spawn
            local = lattice_points(a.s_range, a.lat_range, config.separation_m)
            lattices.append(c.entrance + rotate(local, c.heading_rad) if len(local) else local)
        chosen: list[list[np.ndarray]] = [[] for _ in lattices]
        taken = np.zeros((0, 2))
        next_point = [0] * len(lattices)
        while any(len(chosen[j]) < counts[j] for j in range(len(lattices))):
            for j, grid in enumerate(lattices):
                if len(chosen[j]) == counts[j]:
                    continue
                while next_point[j] < len(grid):
                    p = grid[next_point[j]]
                    next_point[j] += 1
                    if len(taken) == 0 or np.hypot(*(taken - p).T).min() >= config.separation_m:
                        chosen[j].append(p)
                        taken = np.concatenate([taken, p[None]])
                        break
                else:
                    raise NetworkError(self._full_message(j, len(chosen[j]), int(counts[j]), n_agents, config))
        return [np.array(c).reshape(-1, 2) for c in chosen]

    def spawn(self, rng: np.random.Generator, n_agents: int, config: EnvConfig) -> Spawn:
        inflow = self.inflow_of(n_agents)
        if config.spawn == "authors":
            firsts = [self.network.corridors[f.corridor] for f in self.network.inflows]
            return authors_spawn(rng, np.asarray(inflow, dtype=int), config, firsts)
        pos = np.empty((n_agents, 2))
        noise = np.array([self.network.inflows[k].spawn.heading_noise_rad for k in inflow])
        for i, k in enumerate(inflow):
            f = self.network.inflows[k]
            c, a = self.network.corridors[f.corridor], f.spawn
            (s_lo, s_hi), (l_lo, l_hi) = a.s_range, a.lat_range
            p = draw_separated(rng, np.array([s_lo, l_lo]), np.array([s_hi, l_hi]),
                               lambda q, c=c: c.entrance + rotate(q, c.heading_rad), pos[:i], config.separation_m)
            if p is not None:
                pos[i] = p
            else:
                # Crowded, or an unlucky draw: every aircraft from the deterministic placement, in an order drawn
                # at random. check_fleet (at make_env) made sure that it holds the fleet.
                for j, placed in enumerate(self.lattice_placement(n_agents, config)):
                    rows = np.flatnonzero(inflow == j)
                    pos[rows] = placed[rng.permutation(len(rows))]
                break
        entrances = np.array([self.network.corridors[self.network.inflows[k].corridor].entrance for k in inflow])
        to_entrance = entrances - pos
        heading = np.arctan2(to_entrance[:, 1], to_entrance[:, 0])
        heading = wrap_angle(heading + rng.uniform(-1, 1, n_agents) * noise)
        ac = config.aircraft
        speed = rng.uniform(ac.v_min_mps, ac.v_max_mps, n_agents)
        return Spawn(pos, np.asarray(heading, dtype=float), speed)

    def _full_message(self, j: int, held: int, wanted: int, n_agents: int, config: EnvConfig) -> str:
        own = " (episode.aircraft)" if self.network.aircraft == n_agents else ""
        share = f"not {n_agents}{own}" if wanted == n_agents else f"and {n_agents} aircraft{own} put {wanted} there"
        return (f"network {self.name}: the spawn area of inflow {self.network.inflows[j].id!r} holds at most {held} "
                f"aircraft {config.separation_m:.0f} m apart (fewer where it overlaps another's), {share}; enlarge it "
                "(spawn.depth_m, spawn.width_m) or use fewer aircraft")

    def check_fleet(self, n_agents: int, config: EnvConfig) -> None:
        """``n_agents`` aircraft fit the spawn areas on every seed (:meth:`lattice_placement`), and the geometry
        stays within what the observation encodes (:func:`check_observable`).

        :raises NetworkError: one line, with the limit.
        """
        if config.spawn == "authors":
            counts = np.bincount(np.asarray(self.inflow_of(n_agents), dtype=int), minlength=len(self.network.inflows))
            goals = np.array([g.position for g in self.network.goals]).reshape(-1, 2)
            for f, k in zip(self.network.inflows, counts):
                if k:
                    check_authors_spawn(int(k), config, self.name, self.network.corridors[f.corridor], goals)
            boxes = [authors_spawn_box(max(int(k), 1)) for k in counts]
        else:
            self.lattice_placement(n_agents, config)
            boxes = None
        check_observable(self.network, config, self.name, spawn_boxes=boxes)


#: A gap from a corridor's exit to the next one's entrance longer than this many turn radii at full speed, plus the
#: separation, is flagged: a joined route turns within about one radius (paper preset: 1.2 km).
GAP_WARNING_TURN_RADII = 3.0


def plausibility_warnings(net: Network, config: EnvConfig, source: str | None = None) -> list[str]:
    """What a file may not mean, one line each (warnings, not errors: the file is valid): a ``heading_rad`` beyond
    2 pi (degrees under the radians key?), and a gap between an exit and the next entrance longer than
    :data:`GAP_WARNING_TURN_RADII` turn radii at full speed plus the separation (a misplaced corridor?).

    :param source: how the file is named in the lines, as errors name it (default: its ``name``).
    """
    import yaml

    who = source or net.name
    out = []
    try:
        raw = yaml.safe_load(net.text).get("corridors", [])
    except (yaml.YAMLError, AttributeError):
        raw = []
    for k, c in enumerate(raw if isinstance(raw, list) else []):
        h = c.get("heading_rad") if isinstance(c, dict) else None
        if isinstance(h, (int, float)) and not isinstance(h, bool) and abs(h) > 2 * math.pi:
            out.append(f"network {who}: corridors[{k}].heading_rad is {h:g}, beyond 2 pi: degrees under the "
                       f"radians key? (heading_deg takes degrees)")
    ac = config.aircraft
    limit = GAP_WARNING_TURN_RADII * ac.v_max_mps / ac.omega_max_radps + config.separation_m
    for a, b, _ in net.route_edges():
        if b is None:
            continue
        gap = float(np.hypot(*(net.corridors[b].entrance - net.corridors[a].exit)))
        if gap > limit:
            out.append(f"network {who}: the exit of {net.corridor_ids[a]!r} is {gap / 1000:.1f} km from the "
                       f"entrance of {net.corridor_ids[b]!r}, which follows it: more than {GAP_WARNING_TURN_RADII:g} "
                       f"turn radii plus the separation ({limit / 1000:.1f} km); a misplaced corridor?")
    return out


def check_observable(net: Network, config: EnvConfig, name: str,
                     spawn_boxes: list[tuple[tuple[float, float], tuple[float, float]]] | None = None) -> None:
    """Every state the network's layout implies is encoded without clipping: the observation clips each feature to
    ``+-observation.clip``, and the controllers decode the features linearly, so a clipped one would be a wrong
    state. Checked: each corridor's size (``L, w / position_scale_m``); the spawn areas in their corridor's frame
    each exit in the next corridor's frame and each goal in its last corridor's (``s / L``, ``(L - s) / L``,
    ``lat / w``, counting the width of the gate the aircraft comes through); and the distance from each spawn area
    and exit to the goals (``/ position_scale_m``). An aircraft that flies far past its goal can still leave that
    range: no layout bounds a flight.

    :param spawn_boxes: per inflow, where aircraft start (``(s range, lat range)`` in its corridor's frame)
        instead of its spawn area (the authors' spawn: :func:`~corridorsb3.sim.scenario.authors_spawn_box`).
    :raises NetworkError: one line naming the corridor, the feature and the limit.
    """
    clip, scale = config.observation.clip, config.observation.position_scale_m

    def fail(what: str, value: float, fix: str) -> NetworkError:
        return NetworkError(f"network {name}: {what} would be encoded as {value:.3g}, beyond the observation's clip "
                            f"of +-{clip:g} (observation.clip); {fix}")

    if clip <= 1.0:
        raise NetworkError(f"network {name}: observation.clip {clip:g} cannot encode a corridor's own exit "
                           "((L - s) / L is 1 at its entrance); use a clip above 1 (default 10)")

    def in_frame(c: Corridor, points: np.ndarray, slack_m: float, cid: str, where: str) -> None:
        rel = points - c.entrance
        ax = np.array([np.cos(c.heading_rad), np.sin(c.heading_rad)])
        s_signed = rel @ ax
        # s / L and (L - s) / L at the points, each moved by the slack either way along the axis: upstream of the
        # entrance (L - s) / L is the larger, downstream of it s / L.
        up = max(0.0, -(float(s_signed.min()) - slack_m))        # farthest upstream of the entrance, m
        down = max(0.0, float(s_signed.max()) + slack_m)         # farthest downstream of the entrance, m
        lat = np.abs(rel @ np.array([-ax[1], ax[0]])) + slack_m
        if (c.length_m + up) / c.length_m > clip:
            raise fail(f"{where}, {up:.0f} m upstream of corridor {cid!r} (length {c.length_m:g} m): its distance "
                       "to the exit (L - s) / L", (c.length_m + up) / c.length_m,
                       f"make {cid!r} at least {math.ceil(up / (clip - 1))} m long, or bring {where} nearer")
        if down / c.length_m > clip:
            raise fail(f"{where}, {down:.0f} m past the entrance of corridor {cid!r} (length {c.length_m:g} m): its "
                       "distance from the entrance s / L", down / c.length_m,
                       f"make {cid!r} at least {math.ceil(down / clip)} m long, or bring {where} nearer")
        if lat.max() / c.width_m > clip:
            raise fail(f"{where}, {lat.max():.0f} m across corridor {cid!r} (width {c.width_m:g} m): its lateral "
                       "offset lat / w", float(lat.max() / c.width_m),
                       f"make {cid!r} at least {math.ceil(lat.max() / clip)} m wide, or bring {where} nearer its axis")

    goals = np.array([g.position for g in net.goals]).reshape(-1, 2)

    def reachable_goals(corridor: int) -> list[int]:
        """The goals an aircraft in ``corridor`` may be sent to (its own goal feature carries one of them; others
        are seen only within the sensing radius)."""
        out, seen, stack = set(), set(), [corridor]
        while stack:
            k = stack.pop()
            if k in seen:
                continue
            seen.add(k)
            if net.successors[k].goal is not None:
                out.add(net.successors[k].goal)
            stack += list(net.successors[k].corridors)
        return sorted(out)

    def to_goals(points: np.ndarray, corridor: int, where: str) -> None:
        own = goals[reachable_goals(corridor)]
        far = float(np.hypot(*(points[:, None, :] - own[None, :, :]).reshape(-1, 2).T).max()) / scale
        if far > clip:
            raise fail(f"the goals, seen from {where}", float(far), f"keep each goal within {clip * scale:.0f} m "
                       "of where aircraft bound for it fly, or raise observation.position_scale_m")

    for cid, c in zip(net.corridor_ids, net.corridors):
        for value, what in ((c.length_m, "length"), (c.width_m, "width")):
            if value / scale > clip:
                raise fail(f"corridor {cid!r}'s {what} {value:g} m", value / scale,
                           f"keep it within {clip * scale:.0f} m, or raise observation.position_scale_m")
    for j, f in enumerate(net.inflows):
        c, a = net.corridors[f.corridor], f.spawn
        s_range, lat_range = (a.s_range, a.lat_range) if spawn_boxes is None else spawn_boxes[j]
        corners = np.array([[s_, l_] for s_ in s_range for l_ in lat_range])
        world = c.entrance + rotate(corners, c.heading_rad)
        in_frame(c, world, 0.0, net.corridor_ids[f.corridor], f"the spawn area of inflow {f.id!r}")
        to_goals(world, f.corridor, f"the spawn area of inflow {f.id!r}")
    for a, b, g in net.route_edges():
        if b is None:   # after the last exit, the goal in the last corridor's frame
            in_frame(net.corridors[a], goals[g][None, :], 0.0, net.corridor_ids[a], f"goal {net.goal_ids[g]!r}")
            continue
        exit_ = net.corridors[a].exit[None, :]
        in_frame(net.corridors[b], exit_, 0.5 * net.corridors[a].width_m, net.corridor_ids[b],
                 f"the exit of {net.corridor_ids[a]!r}")
        to_goals(exit_, b, f"the exit of {net.corridor_ids[a]!r}")


def network_scenario_class(network: Network, name: str) -> type[NetworkScenario]:
    """The :class:`NetworkScenario` subclass that flies ``network``, registered under ``name`` (its path)."""
    return type("Network", (NetworkScenario,), {
        "network": network, "name": name, "__module__": __name__,
        "description": f"network file: {network.counts()}",
    })
