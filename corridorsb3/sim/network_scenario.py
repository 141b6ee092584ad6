"""The scenario that flies a :class:`~corridorsb3.sim.network.Network`: :func:`network_scenario_class` binds one to
a subclass of :class:`NetworkScenario`, which is what a scenario name that is a file path resolves to
(:mod:`corridorsb3.sim.registry`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .config import EnvConfig
from .geometry import rotate, wrap_angle
from .network import Network, NetworkError
from .network_lints import check_observable
from .scenario import (Layout, Route, Scenario, Spawn, Stream, authors_spawn, authors_spawn_box,
                       check_authors_spawn, draw_separated, lattice_points)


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

    def stream(self) -> Stream | None:
        net = self.network
        if not net.is_stream:
            return None
        return Stream(tuple(f.rate_per_hour for f in net.inflows), net.max_flight_s)

    def stream_spawn(self, rng: np.random.Generator, inflow: int, others: np.ndarray,
                     config: EnvConfig) -> tuple[Route, np.ndarray, float, float] | None:
        f = self.network.inflows[inflow]
        c, a = self.network.corridors[f.corridor], f.spawn
        (s_lo, s_hi), (l_lo, l_hi) = a.s_range, a.lat_range
        sep = config.separation_m
        # Only aircraft that could lie within the separation of the area matter: those within its half-diagonal
        # plus the separation of its centre.
        centre = c.entrance + rotate(np.array([[0.5 * (s_lo + s_hi), 0.0]]), c.heading_rad)[0]
        reach = 0.5 * np.hypot(s_hi - s_lo, l_hi - l_lo) + sep
        near = others[np.hypot(*(others - centre).T) <= reach] if len(others) else others.reshape(0, 2)
        to_world = lambda q: c.entrance + rotate(q, c.heading_rad)  # noqa: E731
        p = draw_separated(rng, np.array([s_lo, l_lo]), np.array([s_hi, l_hi]), to_world, near, sep)
        if p is None:
            # Crowded, or an unlucky draw: a point of the area's lattice clear of the others, drawn at random.
            grid = to_world(lattice_points(a.s_range, a.lat_range, sep)) if sep > 0 else np.zeros((0, 2))
            if len(near) and len(grid):
                grid = grid[(np.hypot(grid[:, None, 0] - near[None, :, 0], grid[:, None, 1] - near[None, :, 1])
                             >= sep).all(axis=1)]
            if not len(grid):
                return None
            p = grid[int(rng.integers(len(grid)))]
        to_entrance = c.entrance - p
        heading = float(wrap_angle(np.arctan2(to_entrance[1], to_entrance[0])
                                   + rng.uniform(-1, 1) * a.heading_noise_rad))
        ac = config.aircraft
        return self._extend((f.corridor,)), p, heading, float(rng.uniform(ac.v_min_mps, ac.v_max_mps))

    def aircraft_mixes(self) -> tuple[dict[str, float] | None, ...]:
        return tuple(dict(f.aircraft) or None for f in self.network.inflows)

    def fleet_inflows(self, n_agents: int) -> np.ndarray:
        return self.inflow_of(n_agents)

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
        placed = np.zeros((0, 2))
        next_point = [0] * len(lattices)
        while any(len(chosen[j]) < counts[j] for j in range(len(lattices))):
            for j, grid in enumerate(lattices):
                if len(chosen[j]) == counts[j]:
                    continue
                while next_point[j] < len(grid):
                    p = grid[next_point[j]]
                    next_point[j] += 1
                    if len(placed) == 0 or np.hypot(*(placed - p).T).min() >= config.separation_m:
                        chosen[j].append(p)
                        placed = np.concatenate([placed, p[None]])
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
        if self.network.is_stream:
            # A stream's aircraft appear one at a time where there is room: each spawn area must hold one.
            if config.spawn == "authors":
                raise NetworkError(f"network {self.name}: spawn 'authors' places a fixed fleet at reset; a stream "
                                   "(rate_per_hour) spawns its aircraft where there is room (spawn: corridor)")
            for f in self.network.inflows:
                if not len(lattice_points(f.spawn.s_range, f.spawn.lat_range, config.separation_m)):
                    raise NetworkError(f"network {self.name}: the spawn area of inflow {f.id!r} holds no aircraft; "
                                       "enlarge it (spawn.depth_m, spawn.width_m)")
            check_observable(self.network, config, self.name)
            return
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


def network_scenario_class(network: Network, name: str) -> type[NetworkScenario]:
    """The :class:`NetworkScenario` subclass that flies ``network``, registered under ``name`` (its path)."""
    return type("Network", (NetworkScenario,), {
        "network": network, "name": name, "__module__": __name__,
        "description": f"network file: {network.counts()}"
                       + (f", a stream of {network.offered_per_h:g} aircraft/h" if network.is_stream else ""),
    })
