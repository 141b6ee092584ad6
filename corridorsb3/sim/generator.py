"""Random corridor networks from the paper's building blocks: chains of corridors joined by turns, merges of
feeders and splits into branches, with one or more inflows and metered goals.

:func:`sample_network` draws one from a seed: the same seed, parameters and aircraft give the same file text. A
draw is written as a network file's text and parsed back (:func:`~corridorsb3.sim.network.parse_network`), so a
sampled network passes every check a file does, and flies identically when written to a file and read back.
:class:`RandomNetworks` is the scenario that gives every episode a network of its own.

The shape, in the frame of the trunk's first corridor (its heading is drawn, so networks point anywhere)::

    feeders (1 per inflow, when 2-3)  ->  trunk: a chain of 1-3 corridors  ->  split into 2-3 branches, or a goal
        merge at the trunk's entrance            each joint a turn or straight on       each branch its own goal

Joints follow the arc an aircraft flies: a corridor's next entrance lies where a turn of the drawn angle on the
drawn radius ends, and the radius is a multiple of the tightest turn of the active aircraft preset
(``v_min / omega_max``: 411 m for ``paper``), and at least the corridor's width. Draws whose corridors or spawn
areas overlap, that cannot hold
``aircraft`` aircraft at separation, or whose geometry the observation would clip are drawn again.

City-scale draws (8-20 corridors, several merges, splits and rejoins: :mod:`corridorsb3.sim.city_generator`) are
mixed in by the ``city`` share, and ``stream_load`` makes every draw a stream at a load near the network's capacity.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

from .aircraft_types import tightest_turn_m
from .config import MAX_EPISODE_S, EnvConfig
from .network import Network, NetworkError, network_from_mapping, parse_network
from .network_lints import check_observable
from .network_scenario import NetworkScenario, network_scenario_class
from .scenario import Episode, Layout, Scenario, Stream, lattice_points

#: Bumped whenever the same parameters and seed would draw another network; models record it.
GENERATOR_VERSION = 1
#: Episode length of random networks, s: a network of the defaults' largest (5 corridors on a route, ~15 km from
#: the spawn to the goal) is flown at the sequencer's pace within it; the paper's 150 s truncates most of them.
EPISODE_S = 400.0
#: Episode length of city draws, s: on 40 city draws (8-20 corridors, routes of 16 km on average and up to 31 km from
#: the spawn) the sequencer's last arrival came at 230-500 s in fleets of 10 and 350-590 s in fleets of 40 (the
#: metering alone spaces 40 arrivals at one goal over 234 s); the slowest, with half again as margin.
CITY_EPISODE_S = 900.0
#: Episode length of stream draws, s: half an hour of traffic, long enough for the queues to settle.
STREAM_EPISODE_S = 1800.0
#: Draws tried per sample before the parameters are declared unsatisfiable.
MAX_TRIES = 200
#: Seeds the generator that decides a sample's kind by the ``city`` share (:func:`sample_network`), beside its seed.
_CITY_PICK = 0xC17
_RANGES = ("length_m", "turn_deg", "radius_factor", "goal_gap_m", "straight_gap_m", "metering_interval_s",
           "city_length_m", "stream_load")
_COUNTS = ("chain", "inflows", "branches", "city_corridors", "city_inflows", "city_goals", "city_rejoins")
#: Ranges that may be ``None`` (the env's metering; fixed fleets).
_OPTIONAL = ("metering_interval_s", "stream_load")
#: The counts' widest ranges.
_LIMITS = {"chain": (1, 3), "inflows": (1, 3), "branches": (1, 3), "city_corridors": (4, 40), "city_inflows": (1, 6),
           "city_goals": (1, 4), "city_rejoins": (0, 3)}


def _unit(h: float) -> np.ndarray:
    return np.array([math.cos(h), math.sin(h)])


def turn_end(point: np.ndarray, heading_rad: float, turn_rad: float, radius_m: float) -> np.ndarray:
    """Where an arc from ``point`` at ``heading_rad``, turning by ``turn_rad`` (positive: left) on ``radius_m``,
    ends, m."""
    sign = 1.0 if turn_rad > 0 else -1.0
    left = np.array([-math.sin(heading_rad), math.cos(heading_rad)])
    h1 = heading_rad + turn_rad
    centre = point + sign * radius_m * left
    return centre - sign * radius_m * np.array([-math.sin(h1), math.cos(h1)])


def _rectangle(entrance: np.ndarray, heading_rad: float, s_range: tuple[float, float], half_width_m: float
               ) -> tuple[tuple[float, float], ...]:
    """The four corners of the box ``s_range`` x ``+-half_width_m`` in the frame of ``entrance, heading``, in order
    around it. Plain floats: the checks run at every draw, and numpy's per-call cost dominates arrays of four."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    x0, y0 = float(entrance[0]), float(entrance[1])
    out = []
    for along, lat in ((s_range[0], -half_width_m), (s_range[1], -half_width_m), (s_range[1], half_width_m),
                       (s_range[0], half_width_m)):
        out.append((x0 + along * c - lat * s, y0 + along * s + lat * c))
    return tuple(out)


def _overlap(a: tuple[tuple[float, float], ...], b: tuple[tuple[float, float], ...]) -> bool:
    """Whether two boxes (corners in order around each) overlap: no separating axis among their edge normals.
    Touching is not overlapping."""
    for box in (a, b):
        for k in range(2):
            ex, ey = box[k + 1][0] - box[k][0], box[k + 1][1] - box[k][1]
            pa = [-ey * x + ex * y for x, y in a]
            pb = [-ey * x + ex * y for x, y in b]
            if max(pa) <= min(pb) or max(pb) <= min(pa):
                return False
    return True


@dataclass
class RandomNetworks(Scenario):
    """Every episode flies a network drawn by :func:`sample_network` (``--scenario random``). Ranges are
    ``[low, high]``, drawn uniformly (counts inclusive).

    :param length_m: each corridor's length (the paper's corridors: 1.2-2.0 km).
    :param width_m: each corridor's width.
    :param turn_deg: a turn's angle, left or right, at a joint, a merge or a split (at most 90).
    :param radius_factor: a turn's radius over the preset's tightest, ``v_min / omega_max``; at least the corridor
        width (which binds under ``authors-code``: 82 m tightest).
    :param straight_probability: chance that a joint of the trunk goes straight on, after a gap.
    :param straight_gap_m: the gap of a joint, a merge or a split that goes straight on.
    :param chain: corridors of the trunk.
    :param inflows: inflows; two or three each come through a feeder corridor that merges into the trunk.
    :param branches: 1: the trunk ends at a goal; 2-3: it splits into that many branches, each to its own goal.
    :param goal_gap_m: from the last exit to its goal.
    :param metering_interval_s: each goal's own metering interval, or ``None``: the env's
        (``metering_per_min``, and so the setting's).
    :param aircraft: every network holds this many aircraft at separation (the largest fleet it will fly).
    :param redraw_every: episodes an episode slot flies its network before drawing another (a seeded reset
        always draws: an evaluation episode depends on its seed alone).
    :param layouts: installed scenarios mixed in, by name, each with its share of the episodes (for instance
        ``{consecutive: 0.15, split: 0.15}``; shares sum to at most 1): such an episode flies that scenario, with its
        own defaults, instead of a drawn network. Default none: every episode draws, as before.
    :param layout_episode_s: episode length of an episode that flies one of ``layouts``, s (default the paper's
        150); drawn networks keep the env's ``episode_s``.
    :param city: share of the episodes that fly a city-scale draw (:mod:`~corridorsb3.sim.city_generator`: a spine
        with merges, splits and rejoins), in ``[0, 1]``, with ``layouts`` at most 1 together. Default 0: none, and
        every seed draws what it drew before.
    :param city_corridors: a city draw's corridors (counts within 4-40). A city holds ``aircraft`` too, its spawn
        areas as deep as that takes (set 40 for fleets of 40; the small draws then keep those of two or three
        inflows, whose areas hold 20 each).
    :param city_inflows: its inflows (1-6): up to three merge at its first corridor, the others join the spine.
    :param city_goals: its goals (1-4), each at the end of its own branch.
    :param city_rejoins: its rejoins (0-3): splits whose two sides merge again. A city of one inflow and no rejoin
        has no merge, one of one goal and no rejoin no split.
    :param city_length_m: a city corridor's length (shorter than ``length_m``: the goals stay within the
        observation's reach of 20 km). Its width, turns, radii and gaps are the small draws'.
    :param city_episode_s: episode length of a city draw, s (default :data:`CITY_EPISODE_S`).
    :param stream_load: ``[low, high]``: every drawn network is a stream instead of a fixed fleet, its inflows
        requesting aircraft at a rate each (the same at every inflow) that loads the binding limit (the busiest
        goal's metering, or ``aircraft`` slots at the sequencer's pace) at a factor drawn from this range
        (:func:`~corridorsb3.sim.city_generator.capacity_per_h`). Not with ``layouts`` (fixed fleets). Default
        ``None``: fixed fleets. One engine flies each episode's own drawn stream (its rates and removal rule).
    :param stream_episode_s: episode length of a stream draw, s (default :data:`STREAM_EPISODE_S`).
    """

    description: ClassVar[str] = ("a network drawn per episode: 1-3 inflows merging, a chain of 1-3 corridors, "
                                  "a split into 2-3 branches or a goal; optionally city-scale networks and streams")
    #: The plugin package's spawn defaults, narrower: feeders' areas stay clear of each other's corridors.
    spawn_width_m: float = 1500.0
    length_m: tuple[float, float] = (1200.0, 2400.0)
    width_m: float = 600.0
    turn_deg: tuple[float, float] = (20.0, 90.0)
    radius_factor: tuple[float, float] = (1.5, 2.5)
    straight_probability: float = 0.25
    straight_gap_m: tuple[float, float] = (300.0, 600.0)
    chain: tuple[int, int] = (1, 3)
    inflows: tuple[int, int] = (1, 3)
    branches: tuple[int, int] = (1, 3)
    goal_gap_m: tuple[float, float] = (800.0, 1000.0)
    metering_interval_s: tuple[float, float] | None = None
    aircraft: int = 10
    redraw_every: int = 1
    layouts: dict[str, float] = field(default_factory=dict)
    layout_episode_s: float = 150.0
    city: float = 0.0
    city_corridors: tuple[int, int] = (8, 20)
    city_inflows: tuple[int, int] = (1, 4)
    city_goals: tuple[int, int] = (1, 3)
    city_rejoins: tuple[int, int] = (1, 2)
    city_length_m: tuple[float, float] = (1000.0, 1600.0)
    city_episode_s: float = CITY_EPISODE_S
    stream_load: tuple[float, float] | None = None
    stream_episode_s: float = STREAM_EPISODE_S

    def validate(self) -> None:
        """Normalise lists (from YAML) to tuples and check every range.

        :raises ValueError: one line naming the parameter.
        """
        for name in _RANGES + _COUNTS:
            v = getattr(self, name)
            if v is None and name in _OPTIONAL:
                continue
            if not isinstance(v, (list, tuple)) or len(v) != 2 or any(
                    isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in v):
                raise ValueError(f"scenario random: {name} must be [low, high], got {v!r}")
            if v[0] > v[1] or v[0] < 0:
                raise ValueError(f"scenario random: {name} must have 0 <= low <= high, got {list(v)}")
            if name in _COUNTS and any(float(x) != int(x) for x in v):
                raise ValueError(f"scenario random: {name} counts whole corridors, got {list(v)}")
            setattr(self, name, tuple(int(x) for x in v) if name in _COUNTS else tuple(float(x) for x in v))
        for name, (lo, hi) in _LIMITS.items():
            v = getattr(self, name)
            if v[0] < lo or v[1] > hi:
                raise ValueError(f"scenario random: {name} must lie within [{lo}, {hi}], got {list(v)}")
        if self.turn_deg[1] > 90.0 or self.turn_deg[0] <= 0.0:
            raise ValueError(f"scenario random: turn_deg must lie within (0, 90], got {list(self.turn_deg)}")
        if self.radius_factor[0] < 1.0:
            raise ValueError("scenario random: radius_factor below 1 asks for turns tighter than the aircraft fly, "
                             f"got {list(self.radius_factor)}")
        if self.length_m[0] <= 0 or self.width_m <= 0 or self.straight_gap_m[0] <= 0 or self.city_length_m[0] <= 0:
            raise ValueError("scenario random: length_m, width_m, straight_gap_m and city_length_m must be positive")
        if not 0.0 <= self.straight_probability <= 1.0:
            raise ValueError(f"scenario random: straight_probability must be in [0, 1], got {self.straight_probability}")
        for name in ("aircraft", "redraw_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"scenario random: {name} must be a positive integer, got {v!r}")
        self._validate_layouts()
        self._validate_city()
        super().validate()

    def _validate_city(self) -> None:
        from .city_generator import fewest_corridors

        c = self.city
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not 0.0 <= c <= 1.0:
            raise ValueError(f"scenario random: city must be a share in [0, 1], got {c!r}")
        self.city = float(c)
        total = self.city + sum(float(v) for v in self.layouts.values())
        if total > 1.0 + 1e-9:
            raise ValueError(f"scenario random: city and the shares of layouts sum to {total:g}, more than 1")
        for name in ("city_episode_s", "stream_episode_s"):
            t = getattr(self, name)
            if isinstance(t, bool) or not isinstance(t, (int, float)) or not 0.0 < t <= MAX_EPISODE_S:
                raise ValueError(f"scenario random: {name} must be in (0, {MAX_EPISODE_S:g}] s, got {t!r}")
            setattr(self, name, float(t))
        need = fewest_corridors(self)
        if need > self.city_corridors[1]:
            raise ValueError(f"scenario random: city_corridors {list(self.city_corridors)} cannot hold the fewest "
                             f"inflows, goals and rejoins drawn ({need} corridors)")
        if self.stream_load is not None:
            if self.stream_load[0] <= 0.0 or self.stream_load[1] > 2.0:
                raise ValueError(f"scenario random: stream_load must lie within (0, 2], got {list(self.stream_load)}")
            if self.layouts:
                raise ValueError("scenario random: stream_load makes every draw a stream, and layouts fly fixed "
                                 "fleets; one engine flies one kind")

    def _validate_layouts(self) -> None:
        from .registry import make_scenario

        if not isinstance(self.layouts, dict):
            raise ValueError(f"scenario random: layouts must map scenario names to shares, got {self.layouts!r}")
        t = self.layout_episode_s
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not 0.0 < t <= MAX_EPISODE_S:
            raise ValueError(f"scenario random: layout_episode_s must be in (0, {MAX_EPISODE_S:g}] s, got {t!r}")
        self.layout_episode_s = float(t)
        built = {}
        for name, share in self.layouts.items():
            if isinstance(share, bool) or not isinstance(share, (int, float)) or not 0.0 < share <= 1.0:
                raise ValueError(f"scenario random: the share of layout {name!r} must be in (0, 1], got {share!r}")
            scn = built[str(name)] = make_scenario(str(name))  # an unknown name: the registry's one line
            if type(scn).draw_episode is not Scenario.draw_episode:
                raise ValueError(f"scenario random: layout {name!r} draws its own layouts; mix fixed layouts only")
        total = sum(float(v) for v in self.layouts.values())
        if total > 1.0 + 1e-9:
            raise ValueError(f"scenario random: the shares of layouts sum to {total:g}, more than 1")
        # In name order: a mapping's order is not kept where a model records it (sorted JSON), and a seed must
        # draw the same kind in training and after loading.
        self._mixed = (tuple(self.layouts.items()),
                       tuple((k, float(self.layouts[k]), built[str(k)]) for k in sorted(self.layouts)))

    def params(self) -> dict[str, Any]:
        """The generator's parameters (this dataclass's fields, lists for ranges), as a model records them."""
        out = {}
        for f in fields(self):
            if f.init:
                v = getattr(self, f.name)
                out[f.name] = list(v) if isinstance(v, tuple) else dict(v) if isinstance(v, dict) else v
        return out

    # --- scenario hooks ----------------------------------------------------------------------------------
    def env_defaults(self) -> dict:
        """Episodes of :data:`EPISODE_S`, as a sampled network's file says."""
        return {"episode_s": EPISODE_S}

    def make_layout(self) -> Layout:
        """The network of seed 0 under the default aircraft: what the env shows before its first reset."""
        return self.network_scenario(0, EnvConfig()).layout()

    def layout_capacity(self) -> tuple[int, int]:
        feeders = self.inflows[1] if self.inflows[1] > 1 else 0
        branches = self.branches[1] if self.branches[1] > 1 else 0
        c, g = feeders + self.chain[1] + branches, self.branches[1]
        if self.city > 0.0:
            c, g = max(c, self.city_corridors[1]), max(g, self.city_goals[1])
        for _, _, scn in self._mixed_layouts():
            c2, g2 = scn.layout_capacity()
            c, g = max(c, c2), max(g, g2)
        return c, g

    def _mixed_layouts(self) -> tuple[tuple[str, float, Scenario], ...]:
        """``(name, share, instance)`` for each of :attr:`layouts`, in name order (checked and built again whenever
        ``layouts`` changed)."""
        cached = getattr(self, "_mixed", None)
        if cached is None or cached[0] != tuple(self.layouts.items()):
            self._validate_layouts()
        return self._mixed[1]

    def corridor_labels(self) -> tuple[str, ...]:
        return tuple(f"C{k + 1}" for k in range(self.layout_capacity()[0]))

    def draw_episode(self, rng: np.random.Generator, previous: Episode | None, seeded: bool,
                     config: EnvConfig) -> Episode:
        """A drawn network for the env's ``episode_s`` (a city draw for :attr:`city_episode_s`, a stream for
        :attr:`stream_episode_s`), or a layout of ``layouts`` for :attr:`layout_episode_s`; an unseeded reset keeps
        the slot's draw for ``redraw_every`` episodes."""
        if not seeded and previous is not None and previous.flown < self.redraw_every:
            return dataclasses.replace(previous, flown=previous.flown + 1)
        city = False
        if self.layouts or self.city > 0.0:
            # Drawn only when layouts or cities are mixed in: without, an episode draws exactly what it drew before.
            pick = float(rng.random())
            for _, share, fixed in self._mixed_layouts():
                if pick < share:
                    return Episode(fixed, int(round(self.layout_episode_s / config.dt_s)))
                pick -= share
            city = pick < self.city
        scn = self.network_scenario(int(rng.integers(2**31 - 1)), config, city=city)
        return Episode(scn, self._drawn_steps(city, config))

    def _drawn_steps(self, city: bool, config: EnvConfig) -> int:
        if self.stream_load is not None:
            return int(round(self.stream_episode_s / config.dt_s))
        return int(round(self.city_episode_s / config.dt_s)) if city else config.n_steps

    def longest_episode_steps(self, config: EnvConfig) -> int:
        mixed = int(round(self.layout_episode_s / config.dt_s)) if self.layouts else 0
        drawn = max(self._drawn_steps(False, config), self._drawn_steps(True, config) if self.city > 0.0 else 0)
        return max(config.n_steps, mixed, drawn)

    def network_scenario(self, seed: int, config: EnvConfig, city: bool = False) -> NetworkScenario:
        """The scenario that flies the network of ``seed`` (:func:`sample_network`), a city draw's with ``city``."""
        net = sample_network(self, seed, config, city=city)
        return network_scenario_class(net, net.name)()

    def stream(self) -> Stream | None:
        """With ``stream_load``, the stream of seed 0's network (:meth:`make_layout`'s), so that the engine knows
        the episodes for streams; else ``None``: fixed fleets."""
        if self.stream_load is None:
            return None
        return self.network_scenario(0, EnvConfig()).stream()

    def check_fleet(self, n_agents: int, config: EnvConfig) -> None:
        if n_agents > self.aircraft:
            raise ValueError(f"scenario random: its networks hold {self.aircraft} aircraft (aircraft), not "
                             f"{n_agents}; raise aircraft")
        if self.layouts and self.layout_episode_s < config.dt_s:
            raise ValueError(f"scenario random: layout_episode_s {self.layout_episode_s:g} s is shorter than one step "
                             f"({config.dt_s:g} s)")
        for _, _, scn in self._mixed_layouts():
            scn.check_fleet(n_agents, config)
        # Parameters that few draws satisfy: refused here, not at a reset hours in (each seed tries 200 draws).
        for seed in range(5):
            sample_network(self, seed, config, city=False)
            if self.city > 0.0:
                sample_network(self, seed, config, city=True)


def sample_network(space: RandomNetworks, seed: int, config: EnvConfig | None = None, with_text: bool = False,
                   city: bool | None = None) -> Network:
    """The network of ``seed`` drawn from ``space`` for ``config``'s aircraft (default: the ``paper`` setting):
    the first of up to :data:`MAX_TRIES` draws that passes the checks (see the module).

    :param with_text: also write it as a network file's text and parse that, as a file is parsed (its ``text``
        and ``sha256`` are then set; without, they are empty: training draws skip the YAML).
    :param city: a city-scale draw (:mod:`~corridorsb3.sim.city_generator`), named ``random-city-SEED``, or a small
        one; ``None``: by ``space.city``, the share of seeds that draw a city (``corridorsb3 networks sample --param
        city=1`` writes one). An episode's reset decides it from the episode's own generator and says which.
    :raises NetworkError: when no draw passes (parameters that ask for too much), one line.
    """
    import yaml

    config = config or EnvConfig()
    if city is None:
        # From a generator of its own, so that the seed's city (or small network) is the one named for it
        # whichever way the kind was decided; and only where cities are mixed in.
        city = space.city > 0.0 and float(np.random.default_rng([seed, _CITY_PICK]).random()) < space.city
    rng = np.random.default_rng(seed)
    name = _name(space, seed, city)
    last = ""
    for _ in range(MAX_TRIES):
        try:
            doc = network_mapping(space, rng, config, seed, city=city)
            head = doc.pop("_comment")
            net = network_from_mapping(doc, name)
            _check_clear(net)
            if space.stream_load is not None:
                load = _as_stream(doc, net, space, rng, config)
                head = f"{head.rstrip().rstrip('.')}; a stream at {load:.2f} of its capacity.\n"
                net = network_from_mapping(doc, name)
            _check_holds(net, space, config)
        except NetworkError as exc:
            last = str(exc)
            continue
        if with_text:
            # Coordinates were rounded before the checks, and YAML writes floats exactly, so this is the same
            # network, now with the text a model records.
            net = parse_network(head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120),
                                name)
        return net
    raise NetworkError(f"scenario random: no network of seed {seed} passed the checks in {MAX_TRIES} draws; the "
                       f"last: {last}")


def _name(space: RandomNetworks, seed: int, city: bool) -> str:
    """``random-SEED``, ``random-city-SEED``, ``random-stream-SEED`` or ``random-city-stream-SEED``: kinds of draw
    never share a name (nor the held-out suite's ``city-12``, ...)."""
    return f"random{'-city' if city else ''}{'-stream' if space.stream_load is not None else ''}-{seed}"


def _as_stream(doc: dict[str, Any], net: Network, space: RandomNetworks, rng: np.random.Generator,
               config: EnvConfig) -> float:
    """The drawn fixed fleet ``doc`` (parsed: ``net``) made a stream at a load drawn from ``space.stream_load``,
    for ``space.aircraft`` slots; returns the load."""
    from .city_generator import as_stream

    load = float(rng.uniform(*space.stream_load))
    as_stream(doc, net, config, space.aircraft, load, space.stream_episode_s)
    return load


def network_mapping(space: RandomNetworks, rng: np.random.Generator, config: EnvConfig, seed: int,
                    city: bool = False) -> dict[str, Any]:
    """One draw, as the content of a network file (unchecked), with a ``_comment`` line for the file's head.

    :param city: a city-scale draw (:func:`~corridorsb3.sim.city_generator.city_mapping`).
    :raises NetworkError: a city draw whose rejoin did not close (drawn again).
    """
    if city:
        from .city_generator import city_mapping

        body, words = city_mapping(space, rng, config)
        name = _name(space, seed, True)
        head = f"# Drawn by corridorsb3's network generator (version {GENERATOR_VERSION}), seed {seed}: {words}.\n"
        return {"format": 1, "name": name, **body,
                "episode": {"aircraft": space.aircraft, "episode_s": space.city_episode_s}, "_comment": head}
    tightest_m = tightest_turn_m(config)   # the aircraft preset's, or the least agile type's of a mix
    u = lambda r: float(rng.uniform(r[0], r[1]))                                 # noqa: E731
    count = lambda r: int(rng.integers(r[0], r[1] + 1))                          # noqa: E731
    # At least the corridor's width: on a tighter arc the next entrance gate reaches back past the exit gate, and
    # an aircraft crosses it before it has left the corridor (no controller then flies it; the authors' preset
    # turns on 82 m).
    radius = lambda: max(u(space.radius_factor) * tightest_m, space.width_m)     # noqa: E731
    n_in, n_chain, n_br = count(space.inflows), count(space.chain), count(space.branches)
    corridors: list[dict[str, Any]] = []
    goals: list[dict[str, Any]] = []

    def corridor(cid: str, entrance: np.ndarray, heading: float, length: float) -> dict[str, Any]:
        c = {"id": cid, "entrance_m": [round(float(entrance[0]), 1), round(float(entrance[1]), 1)],
             "heading_deg": round(math.degrees(math.remainder(heading, 2 * math.pi)), 3),
             "length_m": round(length, 1), "width_m": space.width_m}
        corridors.append(c)
        return c

    def goal_after(c: dict[str, Any], exit_: np.ndarray, heading: float) -> None:
        gid = f"G{len(goals) + 1}"
        p = exit_ + u(space.goal_gap_m) * _unit(heading)
        g = {"id": gid, "position_m": [round(float(p[0]), 1), round(float(p[1]), 1)]}
        if space.metering_interval_s is not None:
            g["metering_interval_s"] = round(u(space.metering_interval_s), 1)
        goals.append(g)
        c["goal"] = gid

    def fan(n: int) -> list[float]:
        """Turns of ``n`` routes that fan out (a split) or in (a merge): one each way, and straight on for a
        third; the side turns of three at least 60 deg, so the outer routes clear the middle one."""
        lo = space.turn_deg[0] if n == 2 else max(space.turn_deg[0], min(60.0, space.turn_deg[1]))
        side = lambda: math.radians(float(rng.uniform(lo, space.turn_deg[1])))  # noqa: E731
        return [side(), -side()] if n == 2 else [side(), 0.0, -side()]

    def shares(n: int) -> list[float]:
        out = [round(1.0 / n, 6)] * (n - 1)
        return out + [round(1.0 - sum(out), 6)]

    heading0 = float(rng.uniform(-math.pi, math.pi))
    start = np.zeros(2)
    # The trunk, a chain.
    entrance, heading = start, heading0
    trunk = []
    for k in range(n_chain):
        length = u(space.length_m)
        trunk.append(corridor(f"T{k + 1}", entrance, heading, length))
        exit_ = entrance + length * _unit(heading)
        if k < n_chain - 1:
            if rng.random() < space.straight_probability:
                entrance = exit_ + u(space.straight_gap_m) * _unit(heading)
            else:
                turn = math.radians(u(space.turn_deg)) * (1.0 if rng.random() < 0.5 else -1.0)
                entrance, heading = turn_end(exit_, heading, turn, radius()), heading + turn
            trunk[-1]["next"] = f"T{k + 2}"
    # The split, or a goal.
    if n_br == 1:
        goal_after(trunk[-1], exit_, heading)
    else:
        ids = []
        for j, turn in enumerate(fan(n_br)):
            at = (exit_ + u(space.straight_gap_m) * _unit(heading) if turn == 0.0
                  else turn_end(exit_, heading, turn, radius()))
            length = u(space.length_m)
            b = corridor(f"B{j + 1}", at, heading + turn, length)
            goal_after(b, at + length * _unit(heading + turn), heading + turn)
            ids.append(b["id"])
        trunk[-1]["next"] = dict(zip(ids, shares(n_br)))
    # The merge: each feeder's exit is where an arc ends at the trunk's entrance (the arc run backwards).
    spawn = {"gap_m": space.spawn_gap_m, "depth_m": space.spawn_depth_m, "width_m": space.spawn_width_m,
             "heading_noise_rad": space.spawn_heading_noise_rad}
    if n_in == 1:
        inflows = [{"id": "in1", "corridor": "T1", "share": 1.0, "spawn": spawn}]
    else:
        inflows = []
        for j, (turn, share) in enumerate(zip(fan(n_in), shares(n_in))):
            h = heading0 - turn
            if turn == 0.0:
                exit_ = start - u(space.straight_gap_m) * _unit(h)
            else:
                exit_ = start - (turn_end(np.zeros(2), h, turn, radius()))
            length = u(space.length_m)
            f = corridor(f"F{j + 1}", exit_ - length * _unit(h), h, length)
            f["next"] = "T1"
            inflows.append({"id": f"in{j + 1}", "corridor": f["id"], "share": share, "spawn": dict(spawn)})
    head = (f"# Drawn by corridorsb3's network generator (version {GENERATOR_VERSION}), seed {seed}: {n_in} "
            f"inflow(s), a chain of {n_chain}, {'a goal' if n_br == 1 else f'a split into {n_br}'}.\n")
    return {"format": 1, "name": _name(space, seed, False), "corridors": corridors, "goals": goals,
            "inflows": inflows, "episode": {"episode_s": EPISODE_S}, "_comment": head}


def _check_holds(net: Network, space: RandomNetworks, config: EnvConfig) -> None:
    """:meth:`NetworkScenario.check_fleet` for ``space.aircraft``, decided without its placement loop where the
    spawn areas lie more than the separation apart: each then holds its own lattice, whatever the others take.

    :raises NetworkError: as ``check_fleet`` does.
    """
    scn = network_scenario_class(net, net.name)()
    if net.is_stream:   # each spawn area holds one aircraft at a time, and nothing clips
        scn.check_fleet(space.aircraft, config)
        return
    sep = config.separation_m
    areas = [_rectangle(net.corridors[f.corridor].entrance, net.corridors[f.corridor].heading_rad,
                        (f.spawn.s_range[0] - sep / 2, f.spawn.s_range[1] + sep / 2), f.spawn.width_m / 2 + sep / 2)
             for f in net.inflows]
    near = any(_overlap(areas[i], areas[j]) for i in range(len(areas)) for j in range(i + 1, len(areas)))
    if config.spawn == "authors" or near:
        try:
            scn.check_fleet(space.aircraft, config)
        except NetworkError:
            raise
        except ValueError as exc:   # the authors' spawn's limits (check_authors_spawn): this draw's, drawn again
            raise NetworkError(str(exc)) from None
        return
    counts = np.bincount(scn.inflow_of(space.aircraft), minlength=len(net.inflows))
    for f, k in zip(net.inflows, counts):
        held = _lattice_size(f.spawn.s_range, f.spawn.lat_range, sep)
        if k > held:
            raise NetworkError(f"network {net.name}: the spawn area of inflow {f.id!r} holds at most {held} aircraft")
    check_observable(net, config, net.name)


@functools.lru_cache(maxsize=64)
def _lattice_size(s_range: tuple[float, float], lat_range: tuple[float, float], sep: float) -> int:
    return len(lattice_points(s_range, lat_range, sep))


def _check_clear(net: Network) -> None:
    """No corridor overlaps another that it is not joined to (its successors, or a sibling at the same merge or
    split), and no inflow's spawn area overlaps a corridor.

    :raises NetworkError: one line naming the two.
    """
    boxes = [_rectangle(c.entrance, c.heading_rad, (0.0, c.length_m), 0.5 * c.width_m) for c in net.corridors]
    joined = set()
    parents: dict[int, list[int]] = {}
    for a, s in enumerate(net.successors):
        for b in s.corridors:
            joined |= {(a, b), (b, a)}
            parents.setdefault(b, []).append(a)
        joined |= {(x, y) for x in s.corridors for y in s.corridors}
    for kids in parents.values():
        joined |= {(x, y) for x in kids for y in kids}
    ids = net.corridor_ids
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            if (a, b) not in joined and _overlap(boxes[a], boxes[b]):
                raise NetworkError(f"network {net.name}: corridors {ids[a]!r} and {ids[b]!r} overlap")
    for f in net.inflows:
        c = net.corridors[f.corridor]
        area = _rectangle(c.entrance, c.heading_rad, f.spawn.s_range, 0.5 * f.spawn.width_m)
        for k, box in enumerate(boxes):
            if _overlap(area, box):
                raise NetworkError(f"network {net.name}: the spawn area of inflow {f.id!r} overlaps corridor "
                                   f"{ids[k]!r}")
