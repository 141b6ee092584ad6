"""Scenarios: the corridor and goal layout, spawning and route assignment, behind a few hooks.

A scenario is a small class (in the spirit of PettingZoo MPE's ``Scenario``); the engine in
:mod:`corridorsb3.sim.engine` does everything else. A subclass is a dataclass whose fields are its parameters, and
it implements :meth:`Scenario.make_layout` and, where needed, overrides :meth:`Scenario.routes`,
:meth:`Scenario.on_exit` and :meth:`Scenario.spawn`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
import functools
from dataclasses import dataclass, field
from enum import IntEnum
import sys
from pathlib import Path
from typing import ClassVar, Mapping, Sequence

import numpy as np

from .config import EnvConfig
from .geometry import Corridor, rotate, wrap_angle


class Phase(IntEnum):
    """Where an aircraft is on the current leg of its route (paper Sec. II.B)."""

    APPROACH = 1   # before the current corridor's entrance gate
    INSIDE = 2     # entered through the entrance, not yet out through the exit
    DEPARTED = 3   # out of the route's last corridor: flying to the goal


@dataclass(frozen=True)
class Goal:
    """A final goal, which is also a metering point: arrivals are accepted at most at the metering rate.

    :param metering_interval_s: least time between two accepted arrivals here; ``None``: the env's
        (``EnvConfig.metering_interval_s``), 0: no metering.
    """

    x_m: float
    y_m: float
    metering_interval_s: float | None = None

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m])


@dataclass(frozen=True)
class Layout:
    """The static airspace: corridors and goals."""

    corridors: tuple[Corridor, ...]
    goals: tuple[Goal, ...]

    def __post_init__(self) -> None:
        if not self.corridors or not self.goals:
            raise ValueError("a layout needs at least one corridor and one goal")

    def corridor_array(self) -> np.ndarray:
        """``(C, 5)``: entrance x, entrance y, heading, length, width."""
        return np.stack([c.as_array() for c in self.corridors])

    def goal_array(self) -> np.ndarray:
        """``(G, 2)`` goal positions in m."""
        return np.stack([g.position for g in self.goals])


@dataclass(frozen=True)
class Route:
    """An aircraft's plan: corridor indices in order, then a goal index.

    ``goal`` may be ``None`` while the route is still open (a split assigns it on exit); it must be set by the
    time the last corridor of the route is exited.
    """

    corridors: tuple[int, ...]
    goal: int | None


@dataclass(frozen=True)
class Spawn:
    """Initial states of ``N`` aircraft: ``pos`` ``(N, 2)`` m, ``heading`` ``(N,)`` rad, ``speed`` ``(N,)`` m/s."""

    pos: np.ndarray
    heading: np.ndarray
    speed: np.ndarray


@dataclass(frozen=True)
class Stream:
    """Continuous traffic in a fleet's slots (a network file whose inflows give ``rate_per_hour``).

    Each inflow requests aircraft as a Poisson process of its rate. A request waits in its inflow's queue (first
    come, first served) until a slot is free and the inflow's spawn area has room at separation; the wait counts
    toward the aircraft's delay. An aircraft leaves its slot when it arrives, or when it has been aloft
    ``max_flight_s`` (removed, reason ``timeout``).

    :param rates_per_h: ``(F,)`` aircraft an hour requested at each inflow.
    :param max_flight_s: the time aloft after which an aircraft is removed; ``None``: none is removed.
    """

    rates_per_h: tuple[float, ...]
    max_flight_s: float | None = None

    @property
    def offered_per_h(self) -> float:
        """Aircraft an hour that the inflows request together."""
        return float(sum(self.rates_per_h))


#: Why an aircraft left a stream's slot (:class:`Stream`), as recorded per flight: still aloft, arrived, removed
#: after ``max_flight_s``.
ALOFT, ARRIVED, TIMEOUT = 0, 1, 2
#: The reasons for removal, by code, as the eval rows name them (``removed_<name>``).
REMOVAL_REASONS = {TIMEOUT: "timeout"}


@dataclass
class Scenario(ABC):
    """Base class of all scenarios. Subclasses implement :meth:`make_layout`, may override the other hooks,
    and set ``description``; a registered scenario's ``name`` is its entry point's name.

    :param spawn_depth_m: aircraft spawn between ``spawn_gap_m`` and ``spawn_gap_m + spawn_depth_m`` upstream
        of the first corridor's entrance, along its axis.
    :param spawn_gap_m: see ``spawn_depth_m``.
    :param spawn_width_m: width of the spawn area, centred on the first corridor's axis.
    :param spawn_heading_noise_rad: headings point at the entrance, plus uniform noise of this half-width.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""

    spawn_depth_m: float = 1800.0
    spawn_gap_m: float = 400.0
    spawn_width_m: float = 3000.0
    spawn_heading_noise_rad: float = 0.35
    _layout: Layout | None = field(default=None, init=False, repr=False, compare=False)

    #: The scenario's default training recipes by setting: file names relative to the folder of the module that
    #: defines the class (a plugin ships its own beside its code), e.g. ``{"paper": "recipes/mine.yaml"}``.
    recipes: ClassVar[Mapping[str, str]] = {}

    # --- hooks ---------------------------------------------------------------------------------------------
    @classmethod
    def default_recipe(cls, setting: str) -> Path | None:
        """The recipe file ``corridorsb3 train`` runs for ``setting`` without ``--recipe``
        (:mod:`corridorsb3.learn.recipe`), rl-baselines3-zoo's tuned hyperparameters per env. Default: the
        :attr:`recipes` entry, beside the class's module; ``None``: the packaged defaults alone."""
        name = cls.recipes.get(setting)
        if name is None:
            return None
        module = sys.modules.get(cls.__module__)
        folder = Path(module.__file__).parent if module is not None and getattr(module, "__file__", None) else Path()
        return folder / name

    @classmethod
    def default_hyperparams(cls) -> dict:
        """The scenario's changes to the packaged training defaults (``corridorsb3/learn/hyperparams/defaults.yml``),
        as HighwayEnv's ``default_config()``; a user's ``--config`` comes on top. Default: none."""
        return {}

    def env_defaults(self) -> dict:
        """:class:`~corridorsb3.sim.config.EnvConfig` fields this scenario sets, under the user's overrides (a network
        file's ``episode.episode_s``). Default: none."""
        return {}

    def corridor_labels(self) -> tuple[str, ...]:
        """A name per corridor, for plots. Default: ``C1``, ``C2``, ..."""
        return tuple(f"C{k + 1}" for k in range(len(self.layout().corridors)))

    def route_arrows(self) -> np.ndarray:
        """``(A, 4)`` the route graph's arrows for plots, ``x0, y0, x1, y1`` in m: from a corridor's exit to each
        corridor or goal that may follow it. Default: none (the plugins' routes are code)."""
        return np.zeros((0, 4))

    def draw_episode(self, rng: np.random.Generator, previous: "Episode | None", seeded: bool,
                     config: EnvConfig) -> "Episode":
        """What an episode about to start flies: a scenario (its layout and hooks) and its length. Default: ``self``
        for the env's ``episode_s``, every episode alike, and ``rng`` is not drawn from. A scenario that draws a
        layout per episode (random networks) returns another; it is told what the episode slot flew before
        (``None`` at its first reset), whether the reset was seeded (a seeded episode must depend on its seed
        alone) and the env's configuration (its aircraft)."""
        return Episode(self, config.n_steps)

    def longest_episode_steps(self, config: EnvConfig) -> int:
        """The most decision steps any episode that :meth:`draw_episode` draws may last (a learner's horizon).
        Default: ``config.n_steps``."""
        return config.n_steps

    def layout_capacity(self) -> tuple[int, int]:
        """The most corridors and goals that any episode's layout has (:meth:`draw_episode`): the size of the
        engine's per-episode tables. Default: this layout's."""
        lay = self.layout()
        return len(lay.corridors), len(lay.goals)

    @abstractmethod
    def make_layout(self) -> Layout:
        """Corridors and goals. Called once; the result is cached by :meth:`layout`."""

    def routes(self, rng: np.random.Generator, n_agents: int) -> list[Route]:
        """Initial routes. Default: every corridor in order, then goal 0."""
        return [Route(tuple(range(len(self.layout().corridors))), 0) for _ in range(n_agents)]

    def on_exit(self, rng: np.random.Generator, agent: int, route: Route, corridor: int) -> Route:
        """Called when aircraft ``agent`` leaves ``corridor`` through its exit gate; may extend the route."""
        return route

    def spawn(self, rng: np.random.Generator, n_agents: int, config: EnvConfig) -> Spawn:
        """Random states upstream of the first corridor, at least ``separation_m`` apart, pointed at it; under
        ``config.spawn == "authors"``, :func:`authors_spawn` instead."""
        first = self.layout().corridors[0]
        if config.spawn == "authors":
            return authors_spawn(rng, np.zeros(n_agents, dtype=int), config, [first])
        s_range, lat_range = self._spawn_box()
        pos_local = _separated_points(rng, n_agents, config.separation_m, s_range=s_range, lat_range=lat_range)
        pos = first.entrance + rotate(pos_local, first.heading_rad)
        to_entrance = first.entrance - pos
        heading = np.arctan2(to_entrance[:, 1], to_entrance[:, 0])
        heading = wrap_angle(heading + rng.uniform(-1, 1, n_agents) * self.spawn_heading_noise_rad)
        ac = config.aircraft
        speed = rng.uniform(ac.v_min_mps, ac.v_max_mps, n_agents)
        return Spawn(pos, np.asarray(heading, dtype=float), speed)

    def _spawn_box(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The spawn area in the first corridor's frame: ``(s range, lat range)``, m."""
        return ((-self.spawn_gap_m - self.spawn_depth_m, -self.spawn_gap_m),
                (-0.5 * self.spawn_width_m, 0.5 * self.spawn_width_m))

    def aircraft_mixes(self) -> tuple[dict[str, float] | None, ...]:
        """Per inflow, the aircraft types its aircraft draw from (preset names with weights), or ``None``: the
        env's (``EnvConfig.aircraft_mix``). The default, ``()``: every aircraft draws from the env's."""
        return ()

    def fleet_inflows(self, n_agents: int) -> np.ndarray:
        """``(N,)`` the inflow of each aircraft of a fixed fleet, for :meth:`aircraft_mixes` (``-1``: none)."""
        return np.full(n_agents, -1, dtype=int)

    def stream(self) -> Stream | None:
        """The continuous traffic that this scenario flies in its fleet's slots; ``None`` (the default): a fixed
        fleet, spawned at reset (:meth:`routes`, :meth:`spawn`), whose aircraft fly until they arrive."""
        return None

    def stream_spawn(self, rng: np.random.Generator, inflow: int, others: np.ndarray,
                     config: EnvConfig) -> tuple[Route, np.ndarray, float, float] | None:
        """A new aircraft of :meth:`stream`'s ``inflow``: its route, position ``(2,)`` m, heading (rad) and speed
        (m/s), at least ``separation_m`` from every row of ``others`` ``(K, 2)`` m (the episode's aircraft aloft);
        ``None`` where the inflow's spawn area has no room now. Only a scenario with a stream implements it."""
        raise TypeError(f"scenario {self.name!r} has no stream; only one whose stream() is not None spawns mid-episode")

    def check_fleet(self, n_agents: int, config: EnvConfig) -> None:
        """Whether ``n_agents`` aircraft can fly this scenario under ``config``, on every seed: called when an env
        or a vector is built, so that a reset hours into a training cannot fail. Default: the spawn area holds
        them (its :func:`lattice_points`), where :meth:`spawn` is the base class's.

        :raises ValueError: one line naming the limit.
        """
        if type(self).spawn is not Scenario.spawn:
            return  # a plugin's own spawn: its own business
        if config.spawn == "authors":
            lay = self.layout()
            check_authors_spawn(n_agents, config, self.name, lay.corridors[0], lay.goal_array())
            return
        held = len(lattice_points(*self._spawn_box(), config.separation_m))
        if n_agents > held:
            raise ValueError(f"scenario {self.name!r}: its spawn area holds at most {held} aircraft "
                             f"{config.separation_m:.0f} m apart, not {n_agents}; enlarge it (spawn_depth_m, "
                             "spawn_width_m) or use fewer aircraft")

    def validate(self) -> None:
        """Every numeric parameter is finite, the spawn area is not negative, and the layout can be built.

        :raises ValueError: naming the parameter (called by ``make_scenario`` and ``make_env``).
        """
        import dataclasses
        import math

        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name.startswith("_") or isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            if not math.isfinite(v):
                raise ValueError(f"scenario {self.name!r}: {f.name} must be a finite number, got {v!r}")
        if min(self.spawn_depth_m, self.spawn_gap_m, self.spawn_width_m, self.spawn_heading_noise_rad) < 0:
            raise ValueError(f"scenario {self.name!r}: the spawn_* parameters must be >= 0")
        try:
            lay = self.layout()
        except (ValueError, TypeError, ArithmeticError) as exc:
            raise ValueError(f"scenario {self.name!r} cannot build its layout: {exc}") from None
        if not (np.isfinite(lay.corridor_array()).all() and np.isfinite(lay.goal_array()).all()):
            raise ValueError(f"scenario {self.name!r} has a corridor or goal that is not finite")

    # --- engine-facing helpers -----------------------------------------------------------------------------
    def layout(self) -> Layout:
        if self._layout is None:
            self._layout = self.make_layout()
        return self._layout


#: The authors' spawn (``random_scenario`` of their scenario files, ``world_size`` 4 km): aircraft k of an inflow
#: starts ``(4 + k) / 3`` km upstream of the entrance, plus jitter of up to 0.3 world sizes on each axis.
AUTHORS_SPAWN_FIRST_M = 4000.0 / 3.0
AUTHORS_SPAWN_STEP_M = 1000.0 / 3.0
AUTHORS_SPAWN_JITTER_M = 1200.0
_AUTHORS_SPAWN_TRIES = 10_000


def authors_spawn_box(n_in_inflow: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where :func:`authors_spawn` may put ``n_in_inflow`` aircraft of one inflow, in its first corridor's frame:
    ``(s range, lat range)``, m."""
    far = AUTHORS_SPAWN_FIRST_M + (n_in_inflow - 1) * AUTHORS_SPAWN_STEP_M
    return ((-far - AUTHORS_SPAWN_JITTER_M, -AUTHORS_SPAWN_FIRST_M + AUTHORS_SPAWN_JITTER_M),
            (-AUTHORS_SPAWN_JITTER_M, AUTHORS_SPAWN_JITTER_M))


def authors_spawn(rng: np.random.Generator, inflow: np.ndarray, config: EnvConfig, corridors: Sequence) -> Spawn:
    """The authors' code's spawn, for each aircraft at the first corridor ``corridors[inflow[i]]`` of its inflow.

    Aircraft ``k`` of an inflow lies ``AUTHORS_SPAWN_FIRST_M + k * AUTHORS_SPAWN_STEP_M`` upstream of the entrance
    along the axis, plus a jitter uniform in ``+-AUTHORS_SPAWN_JITTER_M`` on each axis of the corridor's frame
    (theirs is the world's: the same for their axis-aligned corridors, and rotation-invariant here), redrawn
    until it is ``separation_m`` from every aircraft placed before it (their ``check_agent_collision``, at their
    ``COLLISION_DISTANCE``). Headings are uniform in ``[0, 2 pi)`` and speeds are the minimum (their
    ``reset_velocity``). Should the draws fail, every aircraft sits at its nominal distance without jitter (a
    line ``AUTHORS_SPAWN_STEP_M`` apart, which :func:`check_authors_spawn` makes sure is separated).

    :param inflow: ``(N,)`` index into ``corridors`` of each aircraft's first corridor.
    """
    n = len(inflow)
    pos = np.empty((n, 2))
    rank = np.array([int((inflow[:i] == inflow[i]).sum()) for i in range(n)], dtype=int)
    for i in range(n):
        c = corridors[inflow[i]]
        along = AUTHORS_SPAWN_FIRST_M + rank[i] * AUTHORS_SPAWN_STEP_M
        for _ in range(_AUTHORS_SPAWN_TRIES):
            local = np.array([-along, 0.0]) + rng.uniform(-AUTHORS_SPAWN_JITTER_M, AUTHORS_SPAWN_JITTER_M, 2)
            p = c.entrance + rotate(local[None], c.heading_rad)[0]
            if i == 0 or np.hypot(*(pos[:i] - p).T).min() >= config.separation_m:
                pos[i] = p
                break
        else:
            for j in range(n):
                cj = corridors[inflow[j]]
                nominal = np.array([[-(AUTHORS_SPAWN_FIRST_M + rank[j] * AUTHORS_SPAWN_STEP_M), 0.0]])
                pos[j] = cj.entrance + rotate(nominal, cj.heading_rad)[0]
            break
    heading = wrap_angle(rng.uniform(0.0, 2.0 * np.pi, n))
    return Spawn(pos, heading, np.full(n, config.aircraft.v_min_mps))


def check_authors_spawn(n_in_inflow: int, config: EnvConfig, name: str, corridor: Corridor,
                        goals: np.ndarray) -> None:
    """Whether :func:`authors_spawn` can start ``n_in_inflow`` aircraft of one inflow at ``corridor`` on every seed,
    with what they observe there encoded without clipping: its fallback line is separated, and at every corner
    of :func:`authors_spawn_box` the distance to the exit ``(L - s) / L``, the lateral offset ``lat / w`` and the
    distance to each goal in ``goals`` ``(G, 2)`` (``/ position_scale_m``) stay within ``observation.clip``.

    :raises ValueError: one line, with the largest size that passes.
    """
    if config.separation_m > AUTHORS_SPAWN_STEP_M:
        raise ValueError(f"scenario {name!r}: the authors' spawn queues aircraft {AUTHORS_SPAWN_STEP_M:.0f} m apart, "
                         f"closer than separation_m {config.separation_m:g}")

    def worst(n: int) -> float:
        (s_lo, s_hi), (l_lo, l_hi) = authors_spawn_box(n)
        corners = np.array([[a, b] for a in (s_lo, s_hi) for b in (l_lo, l_hi)])
        world = corridor.entrance + rotate(corners, corridor.heading_rad)
        to_goal = np.hypot(*(world[:, None, :] - np.asarray(goals).reshape(1, -1, 2)).reshape(-1, 2).T).max()
        return max((corridor.length_m - s_lo) / corridor.length_m, l_hi / corridor.width_m,
                   to_goal / config.observation.position_scale_m)

    clip = config.observation.clip
    if worst(n_in_inflow) > clip:
        most = max([k for k in range(1, n_in_inflow) if worst(k) <= clip], default=0)
        raise ValueError(f"scenario {name!r}: the authors' spawn puts aircraft {n_in_inflow} of an inflow "
                         f"{-authors_spawn_box(n_in_inflow)[0][0] / 1000:.1f} km upstream of the entrance, where "
                         f"its observation would be clipped (observation.clip {clip:g}); at most {most} aircraft "
                         "per inflow")


def lattice_points(s_range: tuple[float, float], lat_range: tuple[float, float], min_dist_m: float) -> np.ndarray:
    """``(K, 2)`` points of a hexagonal lattice of spacing ``min_dist_m`` in a rectangle (corridor frame: x = s,
    y = lat), pairwise at least ``min_dist_m`` apart: the placement that :func:`_separated_points` falls back on,
    and so the spawn area's capacity."""
    # A hair over the minimum, so that rounding cannot bring neighbours under it; the counts forgive the same
    # hair, so the outermost points may lie a micrometre beyond the area's edge.
    d = float(min_dist_m) * (1.0 + 1e-9)
    if d <= 0:
        return np.zeros((0, 2))
    (s0, s1), (l0, l1) = sorted(s_range), sorted(lat_range)
    rows = []
    for k in range(int(np.floor((s1 - s0) / (d * np.sqrt(3.0) / 2.0) + 1e-6)) + 1):
        start = l0 + (0.5 * d if k % 2 else 0.0)
        lats = start + d * np.arange(max(0, int(np.floor((l1 - start) / d + 1e-6)) + 1))
        rows.append(np.stack([np.full(lats.shape, s1 - k * d * np.sqrt(3.0) / 2.0), lats], axis=1))
    return np.concatenate(rows) if rows else np.zeros((0, 2))


@functools.lru_cache(maxsize=8)
def _blocks(max_tries: int) -> tuple[tuple[int, int], ...]:
    """``(lo, hi)`` blocks of candidates checked in turn, 8 then doubling: a crowded area rejects many draws, and a
    block costs its size times the aircraft placed, so the first good one is found without checking every draw."""
    out, lo, size = [], 0, 8
    while lo < max_tries:
        out.append((lo, min(lo + size, max_tries)))
        lo, size = lo + size, 2 * size
    return tuple(out)


def draw_separated(rng: np.random.Generator, low: np.ndarray, high: np.ndarray, to_frame, placed: np.ndarray,
                   min_dist_m: float, max_tries: int = 200) -> np.ndarray | None:
    """The first of up to ``max_tries`` uniform draws in the box ``[low, high]`` (``(2,)`` each) that lies, mapped
    by ``to_frame`` (``(T, 2) -> (T, 2)``), at least ``min_dist_m`` from every row of ``placed``; ``None`` if none
    does. It leaves ``rng`` exactly where drawing one candidate at a time and stopping at the first good one would
    (the same candidates, in the same order), at a fraction of the cost: all tries are drawn and checked at once,
    and then the generator is rewound past the ones used."""
    state = rng.bit_generator.state
    cand = to_frame(rng.uniform(low, high, size=(max_tries, 2)))   # the doubles of max_tries (low, high) pairs
    k = 0 if len(placed) == 0 else None
    for lo, hi in _blocks(max_tries) if k is None else ():   # most draws succeed early: blocks that double
        c = cand[lo:hi]
        ok = (np.hypot(c[:, None, 0] - placed[None, :, 0], c[:, None, 1] - placed[None, :, 1])
              >= min_dist_m).all(axis=1)
        if ok.any():
            k = lo + int(np.argmax(ok))
            break
    rng.bit_generator.state = state
    rng.random(2 * (max_tries if k is None else k + 1))   # one double per coordinate, as rng.uniform takes
    return None if k is None else cand[k]


def _separated_points(rng: np.random.Generator, n: int, min_dist_m: float,
                      s_range: tuple[float, float], lat_range: tuple[float, float],
                      max_tries: int = 200) -> np.ndarray:
    """``n`` uniform points in a rectangle (axis-aligned in the corridor frame: x = s, y = lat), pairwise at
    least ``min_dist_m`` apart, by sequential rejection sampling. Where that fails (a crowded area, an unlucky
    draw), ``n`` points of the area's :func:`lattice_points` drawn at random: so a size the lattice holds is
    placed on every seed, and the same seed gives the same points."""
    pts = np.empty((n, 2))
    low, high = np.array([s_range[0], lat_range[0]]), np.array([s_range[1], lat_range[1]])
    for i in range(n):
        p = draw_separated(rng, low, high, lambda q: q, pts[:i], min_dist_m, max_tries)
        if p is not None:
            pts[i] = p
        else:
            grid = lattice_points(s_range, lat_range, min_dist_m)
            if len(grid) < n:
                raise ValueError(
                    f"cannot place {n} aircraft {min_dist_m:.0f} m apart in the spawn area (it holds {len(grid)}); "
                    "enlarge it (spawn_depth_m, spawn_width_m) or use fewer aircraft")
            return grid[np.sort(rng.choice(len(grid), n, replace=False))]
    return pts


def check_routes(layout: Layout, routes: Sequence[Route]) -> None:
    """Raise ValueError if a route names a corridor or goal the layout does not have."""
    n_c, n_g = len(layout.corridors), len(layout.goals)
    for r in routes:
        if not r.corridors or any(not 0 <= c < n_c for c in r.corridors):
            raise ValueError(f"route {r} names a corridor outside 0..{n_c - 1}")
        if r.goal is not None and not 0 <= r.goal < n_g:
            raise ValueError(f"route {r} names a goal outside 0..{n_g - 1}")


@dataclass(frozen=True)
class Episode:
    """What one episode slot flies, as :meth:`Scenario.draw_episode` drew it.

    :param scenario: the episode's scenario: its layout, spawn and routes.
    :param steps: its decision steps (the env's ``n_steps`` unless the scenario mixes layouts of other lengths).
    :param flown: episodes the slot has flown with this draw, this one included (a scenario that redraws every
        ``k`` episodes counts with it).
    """

    scenario: Scenario
    steps: int
    flown: int = 1
