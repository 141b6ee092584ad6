"""The simulation engine: ``B`` independent episodes of one scenario, stepped together in numpy.

All per-aircraft state is flat over the ``B * N`` aircraft (aircraft ``i`` of episode ``b`` is row
``b * N + i``); interactions (neighbours, separation) are masked to aircraft of the same episode. Each episode has
its own copy of the layout's tables (:attr:`Fleet.episode_corridors`, :attr:`Fleet.episode_goals`), so that a
scenario may give every episode a layout of its own (:meth:`~corridorsb3.sim.scenario.Scenario.draw_episode`)
and the episodes still step together. The PettingZoo
env :class:`corridorsb3.CorridorEnv` is this engine with ``B = 1``; the evaluation runs it with many episodes at
once, so one policy call serves every aircraft of a batch.

Rules (see the README): a phase changes only through a gate, crossed forwards within the corridor's width; an
aircraft arrives in phase 3 within ``goal_radius_m`` of its goal when the goal's metering slot is free, and is
then frozen and invisible to the others.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .aircraft_types import AircraftLimits, TypeTable
from .config import EnvConfig
from .dynamics import integrate, scale_action
from .fleet_views import FleetViews
from .geometry import CHEADING, CLENGTH, CWIDTH, corridor_frame, gate_crossed, route_starts, wrap_angle
from .inflow_queues import InflowQueues
from .metering import accept_arrivals, goal_clocks, metering_wait
from .observation import ObservationLayout, sense_entities
from .reward import StepEvents, step_reward
from .scenario import ALOFT, ARRIVED, Episode, Layout, Phase, Route, Scenario, check_routes
from .snapshot import Snapshot
from .state import StateLayout
from .step_result import StepResult
from .stream_slots import StreamSlots

# Plain ints for the hot path: comparing arrays with IntEnum members costs an enum lookup each time.
_APPROACH, _INSIDE, _DEPARTED = (int(p) for p in (Phase.APPROACH, Phase.INSIDE, Phase.DEPARTED))

#: Where the goal rows that an episode's layout lacks sit, m: beyond any sensing radius, so never a graph node.
PADDED_GOAL_M = 1.0e9


def _check_fits(scenario: Scenario, n_agents: int, config: EnvConfig) -> None:
    """``n_agents`` aircraft of ``scenario`` can be spawned on every seed, and sensing stops short of the padded goals.

    :raises ValueError: one line.
    """
    scenario.check_fleet(n_agents, config)
    if config.observation.sensing_radius_m >= 0.1 * PADDED_GOAL_M:
        raise ValueError(f"observation.sensing_radius_m {config.observation.sensing_radius_m:g} would sense the "
                         f"engine's padded goal rows ({PADDED_GOAL_M:g} m away); keep it below "
                         f"{0.1 * PADDED_GOAL_M:g} m")


class Fleet(StreamSlots, FleetViews):
    """``n_envs`` episodes of ``n_agents`` aircraft each.

    :param scenario: the layout and its hooks (or, through its ``draw_episode`` hook, each episode's).
    :param n_agents: aircraft per episode.
    :param config: environment configuration.
    :param n_envs: episodes stepped together.
    """

    def __init__(self, scenario: Scenario, n_agents: int, config: EnvConfig, n_envs: int = 1) -> None:
        _check_fits(scenario, n_agents, config)
        self.scenario = scenario
        self.config = config
        self.n_agents = n_agents
        self.n_envs = n_envs
        c_max, g_max = scenario.layout_capacity()
        #: ``(B, C, 5)`` each episode's corridors (:meth:`Layout.corridor_array`); rows its layout lacks are NaN.
        self.episode_corridors = np.full((n_envs, c_max, 5), np.nan)
        #: ``(B, G, 2)`` each episode's goal positions, m; rows its layout lacks at :data:`PADDED_GOAL_M`.
        self.episode_goals = np.full((n_envs, g_max, 2), PADDED_GOAL_M)
        self._episode_exits = np.full((n_envs, c_max, 2), np.nan)
        self._own_interval_s = np.full((n_envs, g_max), np.nan)
        # Flat views: corridor row of aircraft i is _corridor_table[_corridor_row[i]], its episode's own.
        self._corridor_table = self.episode_corridors.reshape(-1, 5)
        self._exit_table = self._episode_exits.reshape(-1, 2)
        self._goal_table = self.episode_goals.reshape(-1, 2)
        #: What each episode slot flies (:meth:`Scenario.draw_episode`); before its first reset, the fleet's
        #: scenario, flown 0 times.
        self.episodes: list[Episode] = [Episode(scenario, config.n_steps, flown=0)] * n_envs
        self.obs_layout = ObservationLayout.of(config)
        self.state_layout = StateLayout(n_agents, c_max, g_max)
        m = n_envs * n_agents
        self.env_of = np.repeat(np.arange(n_envs), n_agents)            # (M,) episode of each aircraft
        self._corridor_base = self.env_of * c_max
        self._goal_base = self.env_of * g_max
        self._route_starts: list[dict[tuple[int, ...], np.ndarray]] = [{} for _ in range(n_envs)]
        for b in range(n_envs):
            self._load_layout(b, scenario)
        self.rngs = [np.random.default_rng() for _ in range(n_envs)]
        self.pos = np.zeros((m, 2))
        self.heading = np.zeros(m)
        self.speed = np.full(m, config.aircraft.v_min_mps)
        #: ``(M,)`` each aircraft's type (:attr:`aircraft_type`, an index into :attr:`aircraft_types`, drawn at its
        #: spawn) and :attr:`limits`, its limits.
        self._set_types(self._type_table(config))
        self.active = np.zeros(m, dtype=bool)
        self.leg = np.zeros(m, dtype=int)
        self.corridor = np.zeros(m, dtype=int)
        self._corridor_row = self._corridor_base.copy()
        self.phase = np.ones(m, dtype=int)
        self.arrival_step = np.full(m, -1, dtype=int)
        self.routes: list[Route] = [Route((0,), 0)] * m
        self.last_arrival_s = np.full((n_envs, g_max), -np.inf)
        self.step_count = np.zeros(n_envs, dtype=int)
        #: ``(B,)`` decision steps of each episode (:attr:`Episode.steps`): the env's ``n_steps`` unless
        #: the scenario mixes layouts of other lengths.
        self.episode_steps = np.full(n_envs, config.n_steps, dtype=int)
        self._goal_idx = np.zeros(m, dtype=int)
        self._final_leg = np.zeros(m, dtype=bool)
        self._leg_start_m = np.zeros(m)
        # The route ahead (layout 3): the next corridor's flat table row (-1: none, the final leg or an open route)
        # and the route's length to its goal (to the last exit while the goal is open), m.
        self._next_row = np.full(m, -1, dtype=int)
        self._route_len_m = np.zeros(m)
        # FleetViews.route_ahead's arrays, which change only with the routes: kept at each sync, not at each step.
        self._next_gate = np.zeros((m, 2))
        self._next_turn = np.zeros(m)
        #: The continuous traffic flown in the slots (:meth:`Scenario.stream`), or ``None``: a fixed fleet.
        self.stream = scenario.stream()
        #: ``(M,)`` per slot, the number (within its episode, from 0) of the stream's aircraft in it now, or of the
        #: last one that left it; ``-1`` before the first. A fixed fleet's aircraft ``i`` is flight ``i``.
        self.flight = np.full(m, -1, dtype=int)
        #: ``(M,)`` the step at which the slot's aircraft appeared (0 for a fixed fleet), and ``(M,)`` when (s) it
        #: was requested at its inflow (its queueing counts toward its delay).
        self.entry_step = np.zeros(m, dtype=int)
        self.request_s = np.zeros(m)
        #: ``(M,)`` the inflow of the slot's aircraft (a stream's), and why it left (``ALOFT`` while it has not).
        self.inflow = np.zeros(m, dtype=int)
        self.exit_reason = np.full(m, ALOFT, dtype=int)
        #: ``(B,)`` per episode: aircraft spawned into slots so far (a fixed fleet's at reset).
        self.spawned = np.zeros(n_envs, dtype=int)
        #: A stream's requests and queues, per episode (``None`` for a fixed fleet).
        self.queues = None if self.stream is None else InflowQueues(self.stream, n_envs)
        self._spawn_rngs = [np.random.default_rng(0) for _ in range(n_envs)]   # a stream's, drawn at each reset
        #: ``(B,)`` each episode's removal limit, s (its stream's ``max_flight_s``; ``inf``: none), set at its reset.
        self._max_flight_s = np.full(n_envs, np.inf)
        self.snapshot: Snapshot = self._take_snapshot()

    @property
    def episode_scenarios(self) -> list[Scenario]:
        """Each episode slot's scenario: the one it flies, or the fleet's before its first reset."""
        return [e.scenario for e in self.episodes]

    @property
    def layout(self) -> Layout:
        """Episode 0's layout: every episode's where the scenario has one."""
        return self.episodes[0].scenario.layout()

    @property
    def corridors(self) -> np.ndarray:
        """``(C, 5)`` episode 0's corridors (its own rows, no padding): every episode's where the scenario has one
        layout."""
        return self.episode_corridors[0, :len(self.layout.corridors)]

    @property
    def goals(self) -> np.ndarray:
        """``(G, 2)`` episode 0's goals, m (its own rows, no padding): every episode's where the scenario has one
        layout."""
        return self.episode_goals[0, :len(self.layout.goals)]

    def _load_layout(self, b: int, scenario: Scenario) -> None:
        """Episode ``b`` flies ``scenario``'s layout from its next reset: its rows of the tables are rewritten."""
        lay = scenario.layout()
        c, g = len(lay.corridors), len(lay.goals)
        c_max, g_max = self.episode_corridors.shape[1], self.episode_goals.shape[1]
        if c > c_max or g > g_max:
            raise ValueError(f"scenario {scenario.name!r} has {c} corridors and {g} goals; the episode tables hold "
                             f"{c_max} and {g_max} (layout_capacity)")
        self.episode_corridors[b] = np.nan
        self.episode_corridors[b, :c] = lay.corridor_array()
        self._episode_exits[b] = np.nan
        self._episode_exits[b, :c] = [k.exit for k in lay.corridors]
        self.episode_goals[b] = PADDED_GOAL_M
        self.episode_goals[b, :g] = lay.goal_array()
        self._own_interval_s[b] = np.nan
        self._own_interval_s[b, :g] = [np.nan if k.metering_interval_s is None else k.metering_interval_s
                                       for k in lay.goals]
        self._route_starts[b] = {}

    @property
    def per_episode_layouts(self) -> bool:
        """Whether episodes may fly different layouts (the scenario draws one per episode)."""
        return type(self.scenario).draw_episode is not Scenario.draw_episode

    def reconfigure(self, config: EnvConfig) -> None:
        """Fly on under ``config``, checked as a new fleet's is; the state is kept and the snapshot recomputed.

        :raises ValueError: a config the fleet could not have been built with, another observation size, clip or
            layout (the spaces were built from them), or one without the type of an aircraft now flying.
        """
        config.validate()
        old = self.config.observation
        new = config.observation
        if (new.max_nodes, new.clip, new.layout) != (old.max_nodes, old.clip, old.layout):
            raise ValueError("a built env keeps its observation's max_nodes, clip and layout (its spaces hold "
                             "them); build a new env for others")
        _check_fits(self.scenario, self.n_agents, config)
        table = self._type_table(config)   # checked before anything changes
        # An aircraft flying keeps its own type (the table's order may change); the other slots take the first.
        index = np.zeros(self.pos.shape[0], dtype=int)
        # One type before and after: every aircraft flies the new limits (a setting or preset changed).
        for k in ([] if self.type_table.one_type and table.one_type else np.unique(self.aircraft_type[self.active])):
            kind = self.aircraft_types[k]
            if kind not in table.types:
                raise ValueError("the new config drops the aircraft type of aircraft now flying; build a new env "
                                 "for another fleet")
            index[self.active & (self.aircraft_type == k)] = table.types.index(kind)
        self.config = config
        self._set_types(table, index)
        self.speed = np.where(self.active, np.clip(self.speed, self.limits.v_min_mps, self.limits.v_max_mps),
                              self.speed)
        self.refresh()

    def _type_table(self, config: EnvConfig) -> TypeTable:
        """The types of ``config`` and of the scenario's inflows.

        :raises ValueError: types other than ``config.aircraft`` with an observation layout that does not carry an
            aircraft's own limits.
        """
        table = TypeTable.of(config, self.scenario.aircraft_mixes())
        if not table.one_type and config.observation.layout < 3:
            raise ValueError("aircraft of other types than `aircraft` (aircraft_mix, an inflow's aircraft:) need "
                             "observation layout 3, where an aircraft observes its own limits (a baseline's "
                             "--layout 3; a model of layout 3); a zip of layout 2 flies one type")
        return table

    def _set_types(self, table: TypeTable, index: np.ndarray | None = None) -> None:
        """Fly ``table``'s types, each aircraft of type ``index`` ``(M,)`` into them (default: the first,
        ``config.aircraft``)."""
        self.type_table = table
        self.aircraft_types = table.types
        self.aircraft_type = np.zeros(self.pos.shape[0], dtype=int) if index is None else index
        self.limits = AircraftLimits.of_types(self.aircraft_types, self.aircraft_type)

    def draw_types(self, rows: np.ndarray | slice, rng: np.random.Generator, speed: np.ndarray,
                   inflows: np.ndarray) -> np.ndarray:
        """Give aircraft ``rows`` of ``inflows`` a type each (:meth:`TypeTable.draw`), and return their spawn
        ``speed`` (m/s, drawn in ``config.aircraft``'s range) moved into their own range by the same fraction."""
        index = self.type_table.draw(rng, inflows)
        self.aircraft_type[rows] = index
        self.limits.set_rows(rows, self.aircraft_types, index)
        ac, lim = self.config.aircraft, self.limits.rows(rows)
        speed = np.asarray(speed, dtype=float)
        frac = (speed - ac.v_min_mps) / (ac.v_max_mps - ac.v_min_mps)
        own = (lim.v_min_mps == ac.v_min_mps) & (lim.v_max_mps == ac.v_max_mps)
        moved = np.where(own, speed, lim.v_min_mps + frac * (lim.v_max_mps - lim.v_min_mps))
        return np.clip(moved, lim.v_min_mps, lim.v_max_mps)

    # --- episodes ------------------------------------------------------------------------------------------
    def seed_slot(self, b: int, seed: int | None) -> None:
        """Episode slot ``b``'s generator starts from ``seed`` (``None``: OS entropy), for its next resets without a
        seed: an env built with a seed, reset without one."""
        self.rngs[int(b)] = np.random.default_rng(seed)

    def reset(self, envs: Sequence[int], seeds: Sequence[int | None]) -> None:
        """Start new episodes ``envs``; a seed of ``None`` continues that episode slot's generator."""
        n = self.n_agents
        envs = [int(b) for b in envs]
        for b, seed in zip(envs, seeds):
            if seed is not None:
                self.rngs[b] = np.random.default_rng(seed)
            rng = self.rngs[b]
            previous = self.episodes[b]
            episode = self.scenario.draw_episode(rng, previous if previous.flown else None, seed is not None,
                                                 self.config)
            scn = self.episodes[b].scenario
            if episode.scenario is not self.scenario and (episode.scenario.stream() is None) != (self.stream is None):
                raise ValueError(f"scenario {self.scenario.name!r} flies {episode.scenario.name!r} in an episode, a "
                                 f"{'fixed fleet' if self.stream is not None else 'stream'} among the other kind; one "
                                 "engine flies streams or fixed fleets")
            if episode.scenario is not self.scenario and any(episode.scenario.aircraft_mixes()):
                raise ValueError(f"scenario {self.scenario.name!r} flies {episode.scenario.name!r} in an episode, "
                                 "whose inflows give their own aircraft types; mix types with aircraft_mix instead")
            self.episodes[b] = episode
            if episode.scenario is not scn:
                self._load_layout(b, episode.scenario)
            scn = episode.scenario
            self.episode_steps[b] = episode.steps
            self.last_arrival_s[b] = -np.inf
            self.step_count[b] = 0
            if self.stream is not None:
                self._reset_stream(b)
                continue
            rows = slice(b * n, (b + 1) * n)
            self.flight[rows] = np.arange(n)
            self.entry_step[rows] = 0
            self.exit_reason[rows] = ALOFT
            self.spawned[b] = n
            routes = list(scn.routes(rng, n))
            if len(routes) != n:
                raise ValueError(f"scenario {scn.name!r} returned {len(routes)} routes for {n} aircraft")
            check_routes(scn.layout(), routes)
            spawn = scn.spawn(rng, n, self.config)
            rows = slice(b * n, (b + 1) * n)
            self.pos[rows] = np.array(spawn.pos, dtype=float).reshape(n, 2)
            self.heading[rows] = wrap_angle(np.array(spawn.heading, dtype=float).reshape(n))
            self.speed[rows] = self.draw_types(rows, rng, np.array(spawn.speed, dtype=float).reshape(n),
                                               scn.fleet_inflows(n))
            self.active[rows] = True
            self.leg[rows] = 0
            self.corridor[rows] = [r.corridors[0] for r in routes]
            self._corridor_row[rows] = self._corridor_base[rows] + self.corridor[rows]
            self.phase[rows] = _APPROACH
            self.arrival_step[rows] = -1
            self.routes[rows] = routes
        self._sync_routes(self._rows_of(np.asarray(envs, dtype=int)))
        self.refresh()

    def place(self, rows: np.ndarray, pos: np.ndarray, heading: np.ndarray, speed: np.ndarray,
              phase: np.ndarray | None = None) -> None:
        """Put aircraft ``rows`` at a given state (a test's situation, a scripted encounter) without stepping, and
        refresh the snapshot.

        :param pos: ``(R, 2)`` m; ``heading`` ``(R,)`` rad; ``speed`` ``(R,)`` m/s; ``phase`` ``(R,)`` in {1, 2, 3}
            (default: kept).
        :raises ValueError: a speed outside the aircraft's limits or a phase outside {1, 2, 3}.
        """
        rows = np.asarray(rows, dtype=int)
        lim = self.limits.rows(rows)
        speed = np.asarray(speed, dtype=float)
        if np.any(speed < lim.v_min_mps - 1e-9) or np.any(speed > lim.v_max_mps + 1e-9):
            raise ValueError(f"speed must be within each aircraft's limits, [{lim.v_min_mps.min():g}, "
                             f"{lim.v_max_mps.max():g}] m/s for these")
        if phase is not None and not np.isin(phase, (_APPROACH, _INSIDE, _DEPARTED)).all():
            raise ValueError("phase must be 1, 2 or 3")
        self.pos[rows] = pos
        self.heading[rows] = wrap_angle(np.asarray(heading, dtype=float))
        self.speed[rows] = speed
        if phase is not None:
            self.phase[rows] = phase
        self.refresh()

    def assign_routes(self, rows: Sequence[int], routes: Sequence[Route], leg: Sequence[int]) -> None:
        """Give aircraft ``rows`` these routes, each at corridor ``leg`` of it (its length: past the last exit, bound
        for the goal), without stepping (a test's situation, a scripted encounter); then :meth:`place` their state.

        :raises ValueError: a route its episode's layout does not have, or a leg outside ``0..len(corridors)``.
        """
        rows = [int(i) for i in rows]
        for i, route, k in zip(rows, routes, leg, strict=True):
            b = int(self.env_of[i])
            check_routes(self.episodes[b].scenario.layout(), [route])
            if not 0 <= int(k) <= len(route.corridors):
                raise ValueError(f"leg {k} of a route of {len(route.corridors)} corridors")
            self.routes[i] = route
            self.leg[i] = int(k)
            self.corridor[i] = route.corridors[min(int(k), len(route.corridors) - 1)]
        self._sync_routes(np.asarray(rows, dtype=int))
        self.refresh()

    @property
    def running(self) -> np.ndarray:
        """``(B,)`` episodes that the next step advances: those short of their length (:attr:`episode_steps`) with
        an aircraft still flying; a stream's until its length, even with its slots empty."""
        short = self.step_count < self.episode_steps
        if self.stream is not None:
            return short
        return short & self.active.reshape(self.n_envs, -1).any(axis=1)

    @property
    def flying(self) -> np.ndarray:
        """``(M,)`` aircraft that the next step moves: active, in a running episode."""
        return self.active & self.running[self.env_of]

    def freeze_ended(self) -> None:
        """Aircraft of episodes at their length stop flying where they are (inactive, not arrived), so that a batch
        whose episodes have other lengths stops each at its own while the others go on. Every step does it first;
        a reader of the state between steps (a recorder that may not step at all) calls it itself."""
        over = (self.step_count >= self.episode_steps)[self.env_of] & self.active
        if over.any():
            self.active &= ~over
            self.refresh()

    def refresh(self) -> None:
        """Recompute :attr:`snapshot` from the state arrays; every method that changes the state does it."""
        self._corridor_row = self._corridor_base + self.corridor
        self.snapshot = self._take_snapshot()

    def _take_snapshot(self, frame: tuple[np.ndarray, np.ndarray] | None = None,
                       goal_distance: np.ndarray | None = None) -> Snapshot:
        """:param frame: ``(s, lat)`` of the current positions in the current corridors, when the caller has them;
        :param goal_distance: :meth:`goal_distance` likewise."""
        s, lat = corridor_frame(self._corridor_table, self._corridor_row, self.pos) if frame is None else frame
        dist = self.goal_distance() if goal_distance is None else goal_distance
        return Snapshot(s=s, lat=lat, reference=self.reference_points(), target=self.targets(),
                        progress=self._leg_start_m + s, wait=self.metering_wait(), goal_distance=dist,
                        geometry=sense_entities(self.config, self.episode_goals, self.pos, self.active, self.n_envs))

    @property
    def goal_interval_s(self) -> np.ndarray:
        """``(B, G)`` each episode's goals' metering intervals, s: their own, or the env's (read now: the config
        may change)."""
        return np.where(np.isnan(self._own_interval_s), self.config.metering_interval_s, self._own_interval_s)

    def time_s(self) -> np.ndarray:
        """``(M,)`` time of each aircraft's episode."""
        return self.step_count[self.env_of] * self.config.dt_s

    # --- one step ------------------------------------------------------------------------------------------
    def step(self, u: np.ndarray, envs: np.ndarray | None = None) -> StepResult:
        """Advance episodes ``envs`` (default: all) by one step under normalised actions ``u`` ``(M, 2)``.

        Rows of other episodes and of inactive aircraft are ignored. An episode at its length is not advanced: its
        aircraft still flying stop where they are (inactive, not arrived), and the others fly on.
        """
        cfg = self.config
        omega, accel = scale_action(u, self.limits)
        new_pos, new_hdg, new_spd = integrate(self.pos, self.heading, self.speed, omega, accel, cfg.dt_s,
                                              self.limits)
        return self.step_to(new_pos, new_hdg, new_spd, envs)

    def step_to(self, new_pos: np.ndarray, new_hdg: np.ndarray, new_spd: np.ndarray, envs: np.ndarray | None = None
             ) -> StepResult:
        """Advance episodes ``envs`` (default: all) by one step to states flown by some other model of the
        aircraft (another simulator: :mod:`corridorsb3.bridges.bluesky`), then apply the rules as :meth:`step`
        does: gates, routes, metering and arrivals, the snapshot and the reward.

        :param new_pos: ``(M, 2)`` m; ``new_hdg`` ``(M,)`` rad; ``new_spd`` ``(M,)`` m/s, after the step. Rows of
            other episodes and of inactive aircraft are ignored. Returns what :meth:`step` returns.
        """
        cfg = self.config
        self.freeze_ended()
        stepped = np.ones(self.n_envs, dtype=bool) if envs is None else np.isin(np.arange(self.n_envs), envs)
        stepped &= self.step_count < self.episode_steps
        counted = self.active & stepped[self.env_of]
        s0, lat0 = self.snapshot.s, self.snapshot.lat
        pos_before = self.pos
        self.pos = np.where(counted[:, None], new_pos, self.pos)
        self.heading = np.where(counted, wrap_angle(new_hdg), self.heading)
        self.speed = np.where(counted, new_spd, self.speed)
        self.step_count += stepped

        gates, frame = self._advance_phases(counted, s0, lat0)
        dist = self.goal_distance()
        arrived = self._accept_arrivals(counted, dist)
        self.active &= ~arrived
        snap = self.snapshot = self._take_snapshot(frame, dist)

        events = StepEvents.of_step(cfg, self._corridor_table[self._corridor_row], self.phase, self.pos, pos_before,
                                    self.heading, self.speed, counted, snap, gates, arrived, self.n_agents,
                                    self.limits)
        reward, terms = step_reward(cfg.reward, cfg.separation_m, events, episodes=self.n_envs)
        if self.stream is None:
            return StepResult.of(reward, terms, arrived, counted, self.active, self.step_count >= self.episode_steps)
        self.exit_reason[arrived] = ARRIVED
        removed, spawned, exits, removed_obs = self._stream_step(stepped, arrived)
        return StepResult.of(reward, terms, arrived, counted, self.active, self.step_count >= self.episode_steps,
                             stream=stepped, removed=removed, spawned=spawned, exits=exits,
                             removed_observation=removed_obs)

    def _advance_phases(self, counted: np.ndarray, s0: np.ndarray, lat0: np.ndarray
                        ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """Apply gate crossings of the step just integrated; returns the gates crossed per aircraft and the
        corridor frame ``(s, lat)`` of the new positions, or ``None`` where an exit changed a corridor."""
        s1, lat1 = corridor_frame(self._corridor_table, self._corridor_row, self.pos)
        cor = self._corridor_table[self._corridor_row]
        half = 0.5 * cor[:, CWIDTH]
        entered = counted & (self.phase == _APPROACH) & gate_crossed(s0, s1, lat0, lat1, np.zeros_like(s0),
                                                                          half)
        self.phase[entered] = _INSIDE
        exited = counted & (self.phase == _INSIDE) & gate_crossed(s0, s1, lat0, lat1, cor[:, CLENGTH],
                                                                       half)
        for i in np.flatnonzero(exited):
            b = int(self.env_of[i])
            scn = self.episodes[b].scenario
            route = scn.on_exit(self.rngs[b], int(i - b * self.n_agents), self.routes[i], int(self.corridor[i]))
            check_routes(scn.layout(), [route])
            self.routes[i] = route
            self.leg[i] += 1
            if self.leg[i] < len(route.corridors):
                self.corridor[i] = route.corridors[self.leg[i]]
                self._corridor_row[i] = self._corridor_base[i] + self.corridor[i]
                self.phase[i] = _APPROACH
            else:
                if route.goal is None:
                    raise ValueError(f"scenario {scn.name!r} left aircraft {i - b * self.n_agents} "
                                     "without a goal after its last corridor")
                self.phase[i] = _DEPARTED
        if exited.any():
            self._sync_routes(np.flatnonzero(exited))
            return entered.astype(int) + exited.astype(int), None
        return entered.astype(int), (s1, lat1)

    def _sync_routes(self, rows: np.ndarray | None = None) -> None:
        """Refresh the per-aircraft arrays derived from the routes (they change only on reset and on exits).

        :param rows: only these aircraft (their routes or legs changed); default: all.
        """
        for i in range(len(self.routes)) if rows is None else rows:
            r, leg = self.routes[i], self.leg[i]
            self._goal_idx[i] = -1 if r.goal is None else r.goal
            # An open route (goal not yet assigned) will be extended, so its last corridor is not the final leg.
            self._final_leg[i] = r.goal is not None and leg >= len(r.corridors) - 1
            b = int(self.env_of[i])
            starts = self._starts_of(b, r.corridors)
            last = len(r.corridors) - 1
            self._leg_start_m[i] = starts[min(leg, last)]
            self._next_row[i] = self._corridor_base[i] + r.corridors[leg + 1] if leg < last else -1
            end = starts[last] + self.episode_corridors[b, r.corridors[last], CLENGTH]
            if r.goal is not None:
                end += float(np.hypot(*(self.episode_goals[b, r.goal] - self._episode_exits[b, r.corridors[last]])))
            self._route_len_m[i] = end
        self._sync_ahead(slice(None) if rows is None else np.asarray(rows, dtype=int))

    def _sync_ahead(self, rows: np.ndarray | slice) -> None:
        """The next gate and the turn there (:meth:`route_ahead`) of aircraft ``rows``, from their routes."""
        cur = self._corridor_base[rows] + self.corridor[rows]
        nxt = self._next_row[rows]
        has_next = nxt >= 0
        exit_ = self._exit_table[cur]
        goal = self._goal_table[self._goal_base[rows] + np.maximum(self._goal_idx[rows], 0)]
        final = self._final_leg[rows]
        self._next_gate[rows] = np.where(has_next[:, None], self._exit_table[np.maximum(nxt, 0)],
                                         np.where(final[:, None], goal, exit_))
        axis = self._corridor_table[cur, CHEADING]
        to_goal = np.arctan2(goal[:, 1] - exit_[:, 1], goal[:, 0] - exit_[:, 0])
        self._next_turn[rows] = np.where(has_next, self._corridor_table[np.maximum(nxt, 0), CHEADING] - axis,
                                         np.where(final, to_goal - axis, 0.0))

    def _starts_of(self, b: int, corridors: tuple[int, ...]) -> np.ndarray:
        """:func:`~corridorsb3.sim.geometry.route_starts` of a route in episode ``b``'s layout, kept per route."""
        starts = self._route_starts[b].get(corridors)
        if starts is None:
            starts = self._route_starts[b][corridors] = route_starts(self.episode_corridors[b],
                                                                     self._episode_exits[b], corridors)
        return starts

    def route_progress(self) -> np.ndarray:
        """``(M,)`` m along each aircraft's route at the last reset or step (:attr:`snapshot`): its current
        corridor's start on the route plus its along-axis coordinate there (negative before the entrance, past
        the length after the last exit)."""
        return self.snapshot.progress

    def goal_distance(self) -> np.ndarray:
        g = self._goal_idx
        d = np.hypot(*(self._goal_table[self._goal_base + np.maximum(g, 0)] - self.pos).T)
        return np.where(g >= 0, d, np.inf)

    def _accept_arrivals(self, counted: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """The aircraft that arrive in this step (:func:`~corridorsb3.sim.metering.accept_arrivals`); their goals'
        last arrival times and their arrival steps are recorded."""
        ready = counted & (self.phase == _DEPARTED) & (dist <= self.config.goal_radius_m)
        arrived = accept_arrivals(ready, self._goal_base + self._goal_idx, dist, self.step_count * self.config.dt_s,
                                  self.last_arrival_s, self.goal_interval_s)
        self.arrival_step[arrived] = self.step_count[self.env_of[arrived]]
        return arrived

    def metering_wait(self) -> np.ndarray:
        """Per aircraft, the time until its goal accepts the next arrival, over the metering interval."""
        return metering_wait(self._goal_idx, self.env_of, self.goal_interval_s, self.last_arrival_s, self.time_s())

    def goal_clocks(self) -> np.ndarray:
        """``(B, G)``: per episode and goal, the time until it accepts the next arrival, over the interval."""
        return goal_clocks(self.goal_interval_s, self.last_arrival_s, self.step_count * self.config.dt_s)

    def _rows_of(self, envs: np.ndarray) -> np.ndarray:
        """Flat rows of the aircraft of episodes ``envs``, episode by episode."""
        envs = np.asarray(envs, dtype=int)
        return (envs[:, None] * self.n_agents + np.arange(self.n_agents)).reshape(-1)
