"""Corridor networks written in a YAML file: corridors, the route graph (merges and splits), metered goals and
several inflows, flown by the same engine, env and metrics as the plugin scenarios.

The format is documented in ``docs/networks.md``. This module holds its schema and parser: :func:`load_network`
reads and validates a file, and every problem is one :class:`NetworkError` line naming the key path. The scenario
that flies a network is in :mod:`corridorsb3.sim.network_scenario`, the checks of what it asks of the aircraft and
the observation in :mod:`corridorsb3.sim.network_lints`.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .config import AIRCRAFT_PRESETS, MAX_AGENTS, MAX_AIRCRAFT_TYPES
from .geometry import Corridor
from .scenario import Goal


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
    """A traffic source whose aircraft spawn in ``spawn`` and start at ``corridor``: ``share`` of a fixed fleet,
    or a stream of ``rate_per_hour`` aircraft an hour (a Poisson process; one of the two is ``None``). Its aircraft
    draw their types from ``aircraft`` (preset names with weights) where it gives one."""

    id: str
    corridor: int
    share: float | None
    spawn: SpawnArea
    rate_per_hour: float | None = None
    aircraft: tuple[tuple[str, float], ...] = ()   # (preset, weight) of its aircraft; empty: the env's mix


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
    max_flight_s: float | None = None

    @property
    def is_stream(self) -> bool:
        """Whether the inflows are streams at hourly rates (``rate_per_hour``) rather than shares of a fleet."""
        return self.inflows[0].rate_per_hour is not None

    @property
    def offered_per_h(self) -> float:
        """Aircraft an hour that the inflows offer together (0 for a fixed fleet)."""
        return float(sum(f.rate_per_hour or 0.0 for f in self.inflows))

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
_INFLOW_KEYS = {"id", "corridor", "share", "rate_per_hour", "spawn", "aircraft"}
_SPAWN_KEYS = {"gap_m", "depth_m", "width_m", "heading_noise_rad"}
_EPISODE_KEYS = {"aircraft", "episode_s", "max_flight_s"}
#: The highest stream rate an inflow may ask for, aircraft an hour (one every 0.36 s).
MAX_RATE_PER_HOUR = 10_000.0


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
        r.mapping(f, path, _INFLOW_KEYS, required=("corridor",))
        fid = r.ident(f.get("id", str(k)), f"{path}.id")
        corridor = _lookup(r, c_ids, f["corridor"], f"{path}.corridor", "corridor")
        if ("share" in f) == ("rate_per_hour" in f):
            raise r.fail(path, "give exactly one of share (of a fixed fleet) and rate_per_hour (a stream)")
        stream = "rate_per_hour" in f
        if k and stream != (inflows[0].rate_per_hour is not None):
            # A fleet's shares and a stream's rates are different kinds of traffic: one file flies one kind.
            raise r.fail(path, "share and rate_per_hour do not mix in one file: give every inflow a share "
                               "(a fixed fleet) or every inflow a rate_per_hour (a stream)")
        share = None if stream else r.number(f["share"], f"{path}.share", low=0.0, bound=1.0)
        rate = (r.number(f["rate_per_hour"], f"{path}.rate_per_hour", positive=True, bound=MAX_RATE_PER_HOUR)
                if stream else None)
        sp = r.mapping(f.get("spawn", {}), f"{path}.spawn", _SPAWN_KEYS)
        spawn = SpawnArea(**{key: r.number(v, f"{path}.spawn.{key}", low=0.0) for key, v in sp.items()})
        inflows.append(Inflow(fid, corridor, share, spawn, rate, _aircraft_mix(r, f.get("aircraft"),
                                                                               f"{path}.aircraft")))
    if len({f.id for f in inflows}) < len(inflows):
        raise r.fail("inflows", "inflow ids must be unique")
    if inflows[0].share is not None:
        total = sum(f.share for f in inflows)
        if abs(total - 1.0) > _PROBABILITY_TOLERANCE:
            raise r.fail("inflows", f"shares sum to {total:g}, not 1")

    ep = r.mapping(doc.get("episode", {}), "episode", _EPISODE_KEYS)
    aircraft = None
    if "aircraft" in ep:
        a = ep["aircraft"]
        if isinstance(a, bool) or not isinstance(a, int) or not 1 <= a <= MAX_AGENTS:
            raise r.fail("episode.aircraft", f"must be an integer in 1..{MAX_AGENTS}, got {a!r}")
        aircraft = a
    episode_s = (r.number(ep["episode_s"], "episode.episode_s", positive=True, bound=86400.0)
                 if "episode_s" in ep else None)
    max_flight_s = None
    if "max_flight_s" in ep:
        if inflows[0].rate_per_hour is None:
            raise r.fail("episode.max_flight_s", "removes aircraft of a stream; a fixed fleet's aircraft fly until "
                                                 "they arrive or the episode ends (give the inflows rate_per_hour)")
        max_flight_s = r.number(ep["max_flight_s"], "episode.max_flight_s", positive=True, bound=86400.0)
    if inflows[0].rate_per_hour is not None and aircraft is None:
        raise r.fail("episode", "a stream (rate_per_hour) needs episode.aircraft: the most aircraft aloft at once, "
                                "which sets the fleet's slots")

    net = Network(name, tuple(c_ids), tuple(corridors), tuple(successors), tuple(g_ids), tuple(goals),
                  tuple(inflows), aircraft, episode_s, text, hashlib.sha256(text.encode()).hexdigest() if text else "",
                  max_flight_s)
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


def _aircraft_mix(r: _Reader, value: Any, path: str) -> tuple[tuple[str, float], ...]:
    """An inflow's ``aircraft:``: preset names with positive weights (``{paper: 0.7, light: 0.3}``), in name order."""
    if value is None:
        return ()
    if not isinstance(value, dict) or not value or len(value) > MAX_AIRCRAFT_TYPES:
        raise r.fail(path, f"must map 1-{MAX_AIRCRAFT_TYPES} aircraft presets ({', '.join(AIRCRAFT_PRESETS)}) to "
                           f"weights, got {value!r}")
    out = []
    for name in sorted(value, key=str):
        if name not in AIRCRAFT_PRESETS:
            raise r.fail(f"{path}.{name}", f"unknown aircraft preset; known: {', '.join(AIRCRAFT_PRESETS)}")
        out.append((name, r.number(value[name], f"{path}.{name}", positive=True, bound=1e6)))
    return tuple(out)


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
